"""The Linux downloads of `scripts/dist.sh OUT_DIR` hold what they promise: the wheel is
abi3 for CPython >= 3.9 and manylinux 2.17 or older (by its file name and by
`auditwheel show`), and the CLI asks for no glibc symbol newer than 2.17 (its dynamic
symbol versions, read by `objdump -T`). Usage: python check_linux.py OUT_DIR"""

import pathlib
import re
import subprocess
import sys

OLDEST_GLIBC = (2, 17)


def newest_glibc(binary: pathlib.Path) -> tuple:
    dump = subprocess.run(["objdump", "-T", str(binary)], check=True, capture_output=True,
                          text=True).stdout
    versions = {tuple(int(p) for p in v.split(".")) for v in re.findall(r"GLIBC_([0-9.]+)", dump)}
    assert versions, f"{binary}: no GLIBC symbol versions at all (not a glibc binary?)"
    return max(versions)


def main(out: pathlib.Path) -> None:
    wheels = sorted(out.glob("flexlink-*.whl"))
    assert len(wheels) == 1, f"expected one wheel in {out}, found {wheels}"
    wheel = wheels[0]
    tag = re.search(r"-cp39-abi3-(.+)\.whl$", wheel.name)
    assert tag, f"{wheel.name}: not an abi3 wheel for CPython >= 3.9"
    platforms = tag.group(1).split(".")
    assert "manylinux_2_17_x86_64" in platforms, f"{wheel.name}: platform tags {platforms}"
    shown = subprocess.run([sys.executable, "-m", "auditwheel", "show", str(wheel)], check=True,
                           capture_output=True, text=True).stdout
    found = re.search(r'"manylinux_(\d+)_(\d+)_x86_64"', shown)
    assert found, f"auditwheel show names no manylinux tag:\n{shown}"
    policy = (int(found.group(1)), int(found.group(2)))
    assert policy <= OLDEST_GLIBC, f"auditwheel: the wheel needs manylinux_{policy}:\n{shown}"
    cli = out / "linux-x86_64" / "flexlink"
    glibc = newest_glibc(cli)
    assert glibc <= OLDEST_GLIBC, f"{cli} needs glibc {glibc}, newer than {OLDEST_GLIBC}"
    version = subprocess.run([str(cli), "--version"], check=True, capture_output=True,
                             text=True).stdout
    assert version.startswith("flexlink "), version
    print(f"dist linux: {wheel.name} is manylinux_{policy[0]}_{policy[1]} (auditwheel); "
          f"linux-x86_64/flexlink needs glibc {'.'.join(map(str, glibc))}")


if __name__ == "__main__":
    main(pathlib.Path(sys.argv[1]))
