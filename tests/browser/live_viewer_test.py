"""The live viewer in a real browser (headless chromium over the DevTools protocol): the first page
watches a paced `faep explore --view --wait-pages 1` run from its start and must receive the map,
frontier clusters, viewpoints, trajectories and the flown path (the counts the page exposes on
#stats); a second page joins later and must get the whole state (map, flown path). Both render
without console errors and show a non-blank 3D view. Exit 77 (skipped) only when chromium is not installed."""
import argparse
import os
import re
import subprocess
import sys
import tempfile
import time

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import cdp  # noqa: E402

COUNTS = "(() => { const d = document.querySelector('#stats'); return d ? Object.assign({}, d.dataset) : null; })()"


def start_faep(faep, out_dir):
    args = [faep, "explore", "--scene", "maze", "--planner", "faep", "--seed", "1", "--compute-time", "zero",
            "--view", "127.0.0.1:0", "--wait-pages", "1", "--speed", "2", "--linger-s", "30", "--out", out_dir]
    proc = subprocess.Popen(args, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    deadline = time.time() + 60
    while time.time() < deadline:
        line = proc.stderr.readline()
        if not line:
            break
        m = re.search(r"viewer: (http://127\.0\.0\.1:\d+/)", line)
        if m:
            return proc, m.group(1)
    proc.kill()
    raise SystemExit("faep explore --view printed no viewer address")


def check_page(page, name, art_dir, need):
    counts = page.wait_for(COUNTS + " && (" + " && ".join("+%s.%s > 0" % (COUNTS, k) for k in need) + ") && " + COUNTS,
                           timeout_s=90)
    print(name, "counts:", counts)
    failures = []
    if not counts:
        failures.append("%s: no #stats counts" % name)
    else:
        for k in need:
            if int(counts.get(k, 0)) <= 0:
                failures.append("%s: %s = %s, expected > 0" % (name, k, counts.get(k)))
    page.activate()
    page.b.pump(1.0)
    shot = page.screenshot(os.path.join(art_dir, name + ".png"))
    # The 3D view is the page minus the 270 px side panel.
    sd = cdp.pixel_stddev(shot, (0, 0, page.b.width - 290, page.b.height))
    print(name, "3D view pixel stddev %.1f (%s)" % (sd, shot))
    if sd < 8.0:
        failures.append("%s: the 3D view looks blank (pixel stddev %.1f)" % (name, sd))
    failures += ["%s: %s" % (name, e) for e in page.errors()]
    return failures


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--faep", required=True)
    ap.add_argument("--artifacts", required=True)
    a = ap.parse_args()
    if cdp.find_chromium() is None:
        print("SKIP: chromium is not installed (scripts/install-deps installs it)")
        return 77
    os.makedirs(a.artifacts, exist_ok=True)
    with tempfile.TemporaryDirectory() as tmp:
        proc, url = start_faep(a.faep, os.path.join(tmp, "run"))
        browser = cdp.Browser()
        failures = []
        try:
            first = browser.new_page()
            first.navigate(url)
            need = ["voxels", "frontiersSeen", "viewpointsSeen", "trajectories", "flown"]
            failures += check_page(first, "live_viewer", a.artifacts, need)
            # A second page joining mid-run gets the whole state first, then the deltas.
            second = browser.new_page()
            second.navigate(url)
            failures += check_page(second, "live_viewer_second", a.artifacts, ["voxels", "flown"])
            later = first.evaluate(COUNTS)
            if int(later["messages"]) < 10:
                failures.append("the first page got only %s messages" % later["messages"])
        finally:
            browser.close()
            proc.terminate()
            try:
                proc.wait(timeout=20)
            except subprocess.TimeoutExpired:
                proc.kill()
                proc.wait()
    for f in failures:
        print("FAIL:", f)
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
