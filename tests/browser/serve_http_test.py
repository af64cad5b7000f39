"""`faep serve --http` in a real browser (headless chromium over the DevTools protocol): the session
list page shows the session a lockstep `faep sim-vehicle` flies on the maze, its link opens the
viewer, and two pages watching that session receive the map, frontier clusters, viewpoints,
trajectories and the flown path (the counts on #stats), render without console errors and show a
non-blank 3D view; the list page has no console errors either. Exit 77 only without chromium."""
import argparse
import os
import subprocess
import sys
import tempfile

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import cdp  # noqa: E402
import serve_http  # noqa: E402
from live_viewer_test import COUNTS, check_page  # noqa: E402

FIRST_LINK = ("(() => { const t = document.getElementById('sessions'); const a = t && t.querySelector('a.session'); "
              "return a ? a.href : null; })()")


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
        server, listen, http = serve_http.start_serve(a.faep)
        browser = cdp.Browser()
        vehicle = None
        try:
            listing = browser.new_page()
            listing.navigate(http)
            if listing.wait_for("document.getElementById('sessions') !== null", 20) is not True:
                failures.append("the session list page has no #sessions table")
            # The vehicle starts after the list page is open: the session appears in the list.
            vehicle = subprocess.Popen([a.faep, "sim-vehicle", "--connect", listen, "--scene", "maze", "--planner", "faep",
                                        "--seed", "1", "--compute-time", "zero", "--out", os.path.join(tmp, "run")],
                                       stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
            link = listing.wait_for(FIRST_LINK, 60)
            print("session link:", link)
            if not link:
                raise SystemExit("FAIL: no session appeared in the list")
            listing.screenshot(os.path.join(a.artifacts, "serve_http_sessions.png"))
            failures += ["session list: %s" % e for e in listing.errors()]
            # Two pages watch the session at once.
            first, second = browser.new_page(), browser.new_page()
            first.navigate(link)
            second.navigate(link)
            need = ["voxels", "frontiersSeen", "viewpointsSeen", "trajectories", "flown"]
            failures += check_page(first, "serve_http_view", a.artifacts, need)
            failures += check_page(second, "serve_http_view_second", a.artifacts, need)
            header = first.evaluate("document.querySelector('.sess').textContent")
            if "lockstep" not in (header or "") or "faep" not in (header or ""):
                failures.append("the viewer header names no lockstep faep session: %r" % header)
        finally:
            browser.close()
            if vehicle is not None:
                try:
                    vehicle.wait(timeout=300)
                except subprocess.TimeoutExpired:
                    vehicle.kill()
                    vehicle.wait()
                if vehicle.returncode != 0:
                    failures.append("faep sim-vehicle exited %s" % vehicle.returncode)
            serve_http.stop(server)
    for f in failures:
        print("FAIL:", f)
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
