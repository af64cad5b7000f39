"""Benchmark (not a test): what pages watching `faep serve --http` cost the server. A live
`faep sim-vehicle --mode live` flies the office in real time (30 frames/s) through the server, with
0, 1 and 4 headless-chromium pages (tests/browser/cdp.py) watching its session from its first
second; the same command without --http is the baseline. Reports the bytes the pages received per
second (the pages' own #stats data-bytes) and the server process's CPU time (user + sys, wait4).
Usage: bench/serve_http_pages.py --faep build/bin/faep [--time-limit-s 60] [--pages 0,1,4]"""
import argparse
import json
import os
import re
import subprocess
import sys
import tempfile
import time
import urllib.request

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "tests", "browser"))
import cdp  # noqa: E402

BYTES = "(() => { const d = document.querySelector('#stats'); return d ? +d.dataset.bytes : 0; })()"


def run(faep, scene, limit, pages, http):
    with tempfile.TemporaryDirectory() as tmp:
        args = [faep, "serve", "--listen", "127.0.0.1:0", "--log-level", "warn"] + (["--http", "127.0.0.1:0"] if http else [])
        server = subprocess.Popen(args, stdout=subprocess.PIPE, stderr=subprocess.DEVNULL, text=True)
        listen = re.match(r"listening (\S+)", server.stdout.readline()).group(1)
        url = re.match(r"http (\S+)", server.stdout.readline()).group(1) if http else None
        t0 = time.time()
        vehicle = subprocess.Popen([faep, "sim-vehicle", "--connect", listen, "--scene", scene, "--planner", "faep",
                                    "--seed", "1", "--mode", "live", "--time-limit-s", str(limit),
                                    "--out", os.path.join(tmp, "run")], stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        browser, views, got = None, [], 0
        try:
            if pages:
                sid = None
                while sid is None and time.time() - t0 < 30:
                    lst = json.load(urllib.request.urlopen(url + "sessions.json"))
                    sid = lst[0]["id"] if lst else None
                    time.sleep(0.1)
                browser = cdp.Browser()
                for _ in range(pages):
                    p = browser.new_page()
                    p.navigate(url + "view?session=" + sid)
                    views.append(p)
            while vehicle.poll() is None:
                if browser:
                    browser.pump(0.5)
                    got = sum(p.evaluate(BYTES) or 0 for p in views)
                else:
                    time.sleep(0.5)
            wall = time.time() - t0
        finally:
            if browser:
                browser.close()
            server.terminate()
            _, _, usage = os.wait4(server.pid, 0)
        return {"pages": pages if http else "no --http", "wall_s": wall, "cpu_s": usage.ru_utime + usage.ru_stime,
                "bytes": got, "vehicle": vehicle.returncode}


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--faep", required=True)
    ap.add_argument("--scene", default="office")
    ap.add_argument("--time-limit-s", type=float, default=60)
    ap.add_argument("--pages", default="0,1,4")
    a = ap.parse_args()
    rows = [run(a.faep, a.scene, a.time_limit_s, 0, False)]
    for n in [int(x) for x in a.pages.split(",")]:
        rows.append(run(a.faep, a.scene, a.time_limit_s, n, True))
    base = next(r for r in rows if r["pages"] == 0)["cpu_s"]
    print("| pages | wall (s) | server CPU (s) | CPU / 0 pages | bytes received by the pages | bytes/s per page | sim-vehicle exit |")
    print("|---|---|---|---|---|---|---|")
    for r in rows:
        n = r["pages"] if isinstance(r["pages"], int) else 0
        per = r["bytes"] / r["wall_s"] / n if n else 0
        print("| %s | %.1f | %.2f | %.3f | %d | %.0f | %s |" % (r["pages"], r["wall_s"], r["cpu_s"], r["cpu_s"] / base,
                                                             r["bytes"], per, r["vehicle"]))


if __name__ == "__main__":
    main()
