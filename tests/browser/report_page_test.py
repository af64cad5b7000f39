"""report.html of a finished `faep explore` run in a real browser (headless chromium over the
DevTools protocol): the floor-plan map, the five plots and the inline 3D view render without
console errors, and the map and 3D view are not blank. Exit 77 (skipped) only without chromium."""
import argparse
import os
import subprocess
import sys
import tempfile

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import cdp  # noqa: E402

RECT = ("(id => { const r = document.getElementById(id).getBoundingClientRect(); "
        "return [r.left + scrollX, r.top + scrollY, r.width, r.height]; })")


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--faep", required=True)
    ap.add_argument("--artifacts", required=True)
    a = ap.parse_args()
    if cdp.find_chromium() is None:
        print("SKIP: chromium is not installed (scripts/install-deps installs it)")
        return 77
    os.makedirs(a.artifacts, exist_ok=True)
    failures = []
    with tempfile.TemporaryDirectory() as tmp:
        out = os.path.join(tmp, "run")
        subprocess.run([a.faep, "explore", "--scene", "maze", "--planner", "faep", "--seed", "1", "--compute-time", "zero",
                        "--out", out], check=True, stdout=subprocess.DEVNULL, timeout=600)
        browser = cdp.Browser(width=1200, height=900)
        try:
            page = browser.new_page()
            page.navigate("file://" + os.path.join(out, "report.html"))
            status = page.wait_for("(() => { const s = document.getElementById('report-status'); "
                                   "return s && s.dataset.plots ? Object.assign({}, s.dataset) : null; })()", 60)
            view = page.wait_for("(() => { const s = document.querySelector('#stats'); "
                                 "return s && +s.dataset.voxels > 0 ? Object.assign({}, s.dataset) : null; })()", 60)
            print("report status:", status, "3D view:", view)
            if not status or int(status.get("map", 0)) <= 0:
                failures.append("the floor-plan map was not drawn: %s" % status)
            if not status or int(status.get("plots", 0)) < 5:
                failures.append("expected 5 plots drawn, got %s" % status)
            if not view or int(view.get("voxels", 0)) <= 0 or int(view.get("flown", 0)) <= 0:
                failures.append("the 3D view shows no map or path: %s" % view)
            browser.pump(1.0)
            height = page.evaluate("document.documentElement.scrollHeight")
            page.screenshot(os.path.join(a.artifacts, "report_page.png"), {"x": 0, "y": 0, "width": 1200, "height": height})
            for element in ("map", "faep-viewer", "speed"):
                x, y, w, h = page.evaluate(RECT + "('%s')" % element)
                shot = page.screenshot(os.path.join(a.artifacts, "report_%s.png" % element),
                                       {"x": x, "y": y, "width": w, "height": h})
                sd = cdp.pixel_stddev(shot)
                print("%s: pixel stddev %.1f" % (element, sd))
                if sd < 8.0:
                    failures.append("%s looks blank (pixel stddev %.1f)" % (element, sd))
            failures += page.errors()
        finally:
            browser.close()
    for f in failures:
        print("FAIL:", f)
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
