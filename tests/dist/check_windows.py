"""The Windows downloads of `scripts/dist.sh OUT_DIR`, run under Wine, equal the Linux
ones: `flexlink.exe paper` writes Linux's `table3.md` byte for byte; a C master built
with MinGW-w64 steps the FMUs' win64 DLLs through the FMI 2.0 C API and equals the same
master on the linux64 libraries to 1e-12; the SDK example `rig.c` built with MinGW
against `flexlink.dll` prints `flexlink run`'s commands exactly.
Usage: python check_windows.py OUT_DIR WORK_DIR (WORK_DIR: scratch, and the Wine prefix)"""

import os
import pathlib
import shutil
import subprocess
import sys
import xml.etree.ElementTree as ET
import zipfile

HERE = pathlib.Path(__file__).resolve().parent
REPO = HERE.parent.parent
MINGW = "x86_64-w64-mingw32-gcc"
# The FMUs' loop: the paper's case 3 (one mode: 4 states), 1 s at its 1 ms step.
STATES, STEPS, STEP_S = 4, 1000, "0.001"
# Two builds of the same Rust code for two platforms, both on the portable kernel
# (FLEXLINK_KERNEL=portable: the SIMD kernel sums in another order): the numbers may
# differ only where the platforms' libm differ (last bits of exp/sin), far below 1e-12
# relative over 1 s of a damped loop.
TOLERANCE = 1e-12


# Both sides on the portable kernel: what makes the platforms' numbers identical.
PORTABLE = dict(os.environ, FLEXLINK_KERNEL="portable")


def wine_env(work: pathlib.Path) -> dict:
    return dict(PORTABLE, WINEPREFIX=str(work / "wine-prefix"), WINEDEBUG="-all")


def wine_program() -> str:
    for candidate in ["/usr/lib/wine/wine64", shutil.which("wine64") or "", shutil.which("wine") or ""]:
        if candidate and os.access(candidate, os.X_OK):
            return candidate
    raise SystemExit("check_windows: no wine64")


def prepare_prefix(work: pathlib.Path, wine: str) -> dict:
    """A Wine prefix of this check's own, with the ProcessPrng stand-in Wine 8 lacks."""
    env = wine_env(work)
    system32 = work / "wine-prefix" / "drive_c" / "windows" / "system32"
    if not system32.is_dir():
        subprocess.run([wine, "wineboot", "-i"], env=env, check=True, capture_output=True)
    subprocess.run([MINGW, "-O2", "-shared", "-o", str(system32 / "bcryptprimitives.dll"),
                    str(HERE / "bcryptprimitives.c"), "-ladvapi32"], check=True)
    return env


def windows_path(path: pathlib.Path) -> str:
    return "Z:" + str(path.resolve()).replace("/", "\\")


def run(args, **kw) -> str:
    done = subprocess.run(args, capture_output=True, text=True, **kw)
    assert done.returncode == 0, f"{args[:3]}... exit {done.returncode}:\n{done.stderr[-2000:]}"
    return done.stdout.replace("\r\n", "\n")


def check_paper(out, work, wine, env):
    linux, windows = work / "paper-linux", work / "paper-windows"
    for d in (linux, windows):
        shutil.rmtree(d, ignore_errors=True)
    run([str(out / "linux-x86_64" / "flexlink"), "paper", "--out", str(linux)],
        env=PORTABLE)
    run([wine, str(out / "windows-x86_64" / "flexlink.exe"), "paper", "--out",
         windows_path(windows)], env=env)
    a, b = (linux / "table3.md").read_bytes(), (windows / "table3.md").read_bytes()
    assert a == b, f"table3.md differs between Linux and Windows:\n{a.decode()}\n---\n{b.decode()}"
    print("dist windows: flexlink.exe paper under Wine writes Linux's table3.md byte for byte")


def unpack(fmu: pathlib.Path, into: pathlib.Path) -> tuple:
    shutil.rmtree(into, ignore_errors=True)
    with zipfile.ZipFile(fmu) as z:
        z.extractall(into)
    root = ET.parse(into / "modelDescription.xml").getroot()
    name = root.get("modelName")
    for folder, ext in (("linux64", "so"), ("win64", "dll")):
        lib = into / "binaries" / folder / f"{name}.{ext}"
        assert lib.is_file(), f"{fmu.name} carries no binaries/{folder}/{lib.name}"
    return into, name, root.get("guid")


def loop_rows(text: str) -> list:
    rows = [[float(v) for v in line.split(",")] for line in text.strip().splitlines()]
    assert len(rows) == STEPS, f"{len(rows)} rows, expected {STEPS}"
    return rows


def check_fmus(out, work, wine, env):
    units = [unpack(out / "fmu" / f"{n}.fmu", work / "fmu" / n)
             for n in ("flexlink_plant", "flexlink_controller")]
    source = HERE / "fmu_loop.c"
    linux_exe, windows_exe = work / "fmu_loop", work / "fmu_loop.exe"
    run(["cc", "-O2", "-std=c99", "-Wall", "-Werror", str(source), "-ldl", "-o", str(linux_exe)])
    run([MINGW, "-O2", "-std=c99", "-Wall", "-Werror", str(source), "-o", str(windows_exe)])

    def args(folder, ext, to_path, to_uri):
        a = []
        for into, name, guid in units:
            lib = into / "binaries" / folder / f"{name}.{ext}"
            a += [to_path(lib), guid, to_uri(into / "resources")]
        return a + [str(STATES), str(STEPS), STEP_S]

    linux = loop_rows(run([str(linux_exe)] + args(
        "linux64", "so", str, lambda p: p.resolve().as_uri()),
        env=PORTABLE))
    windows = loop_rows(run([wine, str(windows_exe)] + args(
        "win64", "dll", windows_path, lambda p: "file:///" + windows_path(p).replace("\\", "/")),
        env=env))
    worst = max(abs(a - b) / max(1.0, abs(a)) for ra, rb in zip(linux, windows)
                for a, b in zip(ra, rb))
    assert worst <= TOLERANCE, f"the win64 units differ from the linux64 ones by {worst:.3e}"
    assert max(abs(r[2]) for r in linux) > 0.1, "the loop did not move the link"
    print(f"dist windows: the FMUs' win64 DLLs under Wine equal the linux64 units "
          f"({STEPS} steps, largest difference {worst:.1e}, tolerance {TOLERANCE:.0e})")


def check_sdk(out, work, wine, env):
    sdk = out / "windows-x86_64" / "sdk"
    exe_dir = work / "sdk-rig"
    shutil.rmtree(exe_dir, ignore_errors=True)
    exe_dir.mkdir(parents=True)
    exe = exe_dir / "rig.exe"
    run([MINGW, "-std=c99", "-Wall", "-Werror", str(sdk / "share" / "flexlink" / "rig.c"),
         "-I", str(sdk / "include"), "-L", str(sdk / "lib"), "-lflexlink", "-o", str(exe)])
    # Windows finds a program's DLLs beside it.
    shutil.copy(sdk / "lib" / "flexlink.dll", exe_dir / "flexlink.dll")
    scenario = REPO / "scenarios" / "quanser_rfl.toml"
    printed = run([wine, str(exe), windows_path(scenario)], env=env)
    rig = [tuple(float(v) for v in line.split(",")) for line in printed.strip().splitlines()]
    run_dir = work / "sdk-run"
    shutil.rmtree(run_dir, ignore_errors=True)
    run([str(out / "linux-x86_64" / "flexlink"), "run", str(scenario), "--out", str(run_dir)],
        env=PORTABLE)
    lines = (run_dir / "trajectory.csv").read_text().strip().splitlines()
    header = lines[0].split(",")
    t, u = header.index("t"), header.index("u")
    expected = [(float(r.split(",")[t]), float(r.split(",")[u])) for r in lines[1:]]
    assert len(rig) == len(expected), f"rig.exe printed {len(rig)} samples, flexlink run {len(expected)}"
    differing = [k for k, (a, b) in enumerate(zip(rig, expected)) if a != b]
    assert not differing, f"rig.exe differs from flexlink run first at sample {differing[0]}: " \
                          f"{rig[differing[0]]} vs {expected[differing[0]]}"
    print(f"dist windows: the SDK's rig.c (MinGW, flexlink.dll) under Wine equals flexlink run "
          f"exactly ({len(rig)} samples)")


def main(out: pathlib.Path, work: pathlib.Path) -> None:
    work.mkdir(parents=True, exist_ok=True)
    wine = wine_program()
    env = prepare_prefix(work, wine)
    check_paper(out, work, wine, env)
    check_fmus(out, work, wine, env)
    check_sdk(out, work, wine, env)


if __name__ == "__main__":
    main(pathlib.Path(sys.argv[1]).resolve(), pathlib.Path(sys.argv[2]).resolve())
