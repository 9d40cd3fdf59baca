"""Open each report.html in headless Chromium (from disk, network disabled) and check
from the page itself that it works: the animation advanced frames, the slider moved it,
every figure rendered, no script error; and that a screenshot is not blank.

    python tests/browser/check_reports.py RUN_DIR PAPER_DIR MONTECARLO_DIR [OTHER_DIR...]

Any further directories (a sweep, a comparison) get the checks of a non-animated page.
"""

import json
import pathlib
import re
import shutil
import subprocess
import sys
import tempfile

FLAGS = [
    "--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
    "--disable-background-networking", "--disable-component-update", "--disable-sync",
    # No network: every connection goes to a closed port, every name resolves to nothing.
    "--proxy-server=127.0.0.1:9", "--host-resolver-rules=MAP * ~NOTFOUND",
]


def chromium():
    for name in ("chromium", "chromium-browser", "google-chrome"):
        path = shutil.which(name)
        if path:
            return path
    sys.exit("chromium is not installed (apt-get install -y chromium)")


def run(args):
    with tempfile.TemporaryDirectory() as profile:
        out = subprocess.run([chromium(), *FLAGS, f"--user-data-dir={profile}", *args],
                             capture_output=True, text=True, timeout=180)
    return out.stdout


def selftest(report):
    dom = run(["--virtual-time-budget=5000", "--dump-dom", report.as_uri() + "#run-selftest"])
    found = re.search(r'<pre id="selftest">(.*?)</pre>', dom, re.S)
    if not found:
        raise AssertionError(f"{report}: no self-test verdict in the page")
    return json.loads(found.group(1).replace("&quot;", '"').replace("&amp;", "&"))


def not_blank(png):
    from PIL import Image

    img = Image.open(png).convert("RGB").resize((320, 320))
    flat = getattr(img, "get_flattened_data", None) or img.getdata
    pixels = list(flat())
    colours = len(set(pixels))
    ink = sum(1 for p in pixels if sum(p) < 600) / len(pixels)
    assert colours > 50 and ink > 0.03, f"{png}: looks blank ({colours} colours, {ink:.1%} ink)"


def main(run_dir, paper_dir, mc_dir, *others):
    checks = [(pathlib.Path(run_dir), True), (pathlib.Path(paper_dir), False),
              (pathlib.Path(mc_dir), False)] + [(pathlib.Path(d), False) for d in others]
    for directory, animated in checks:
        report = (directory / "report.html").resolve()
        s = selftest(report)
        print(f"{report}: {s}")
        assert s["done"], "the self-test did not finish"
        assert s["errors"] == [], f"script errors: {s['errors']}"
        assert s["figures"] == s["figures_rendered"], "a figure did not render"
        if animated:
            assert s["animation"] and s["advanced"], "the animation did not advance"
            assert s["slider_moved"], "the slider did not move the link"
            assert s["figures"] >= 3, "a run report shows its figures"
        text = report.read_text()
        assert "http://" not in text.replace("http://www.w3.org/", ""), "a network reference"
        assert "https://" not in text, "a network reference"
    shot = pathlib.Path(tempfile.mkdtemp()) / "run.png"
    run(["--window-size=1280,1600", "--virtual-time-budget=3000", f"--screenshot={shot}",
         (pathlib.Path(run_dir) / "report.html").resolve().as_uri()])
    not_blank(shot)
    print(f"screenshot {shot}: not blank")


if __name__ == "__main__":
    main(*sys.argv[1:])
