"""Benchmark (not a test): what watching pages cost. Flies `faep explore --view` paced in real time
with 0, 1 and 4 headless-chromium pages (tests/browser/cdp.py) watching from the start, and
reports the bytes sent to the pages per second and the faep process's CPU time (user + sys),
against the same run without --view.
Usage: bench/viewer_pages.py --faep build/bin/faep [--scene office] [--time-limit-s 60]"""
import argparse
import os
import re
import subprocess
import sys
import tempfile
import time

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "tests", "browser"))
import cdp  # noqa: E402


def run(faep, scene, limit, pages, view):
    """One paced run; bytes per second are per simulated (= wall, when paced) second."""
    with tempfile.TemporaryDirectory() as tmp:
        args = [faep, "explore", "--scene", scene, "--planner", "faep", "--seed", "1", "--compute-time", "zero",
                "--time-limit-s", str(limit), "--speed", "1", "--out", os.path.join(tmp, "run")]
        if view:
            args += ["--view", "127.0.0.1:0", "--wait-pages", str(pages)]
        t0 = time.time()
        proc = subprocess.Popen(args, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
        browser, url, sent = None, None, None
        try:
            if view:
                for line in proc.stderr:
                    m = re.search(r"viewer: (http://\S+)", line)
                    if m:
                        url = m.group(1)
                        break
                if pages:
                    browser = cdp.Browser()
                    for _ in range(pages):
                        browser.new_page().navigate(url)
            err = proc.stderr.read()
            m = re.search(r"viewer: (\d+) page\(s\) served, ([\d.]+) MB sent", err)
            sent = float(m.group(2)) * 1e6 if m else 0.0
            _, status, usage = os.wait4(proc.pid, 0)
            proc.returncode = os.waitstatus_to_exitcode(status)
        finally:
            if browser:
                browser.close()
        return {"pages": pages if view else "-", "wall_s": time.time() - t0, "cpu_s": usage.ru_utime + usage.ru_stime,
                "bytes": sent}


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--faep", required=True)
    ap.add_argument("--scene", default="office")
    ap.add_argument("--time-limit-s", type=float, default=60)
    a = ap.parse_args()
    rows = [run(a.faep, a.scene, a.time_limit_s, 0, False)]
    for n in (0, 1, 4):
        rows.append(run(a.faep, a.scene, a.time_limit_s, n, True))
    base = rows[0]["cpu_s"]
    print("| pages | wall (s) | faep CPU (s) | CPU added vs no --view (s) | bytes sent | bytes/s per page |")
    print("|---|---|---|---|---|---|")
    for r in rows:
        per_page = r["bytes"] / a.time_limit_s / r["pages"] if isinstance(r["pages"], int) and r["pages"] > 0 else 0
        print("| %s | %.1f | %.2f | %+.2f | %.0f | %.0f |" % (r["pages"] if r["pages"] != "-" else "no --view", r["wall_s"],
                                                           r["cpu_s"], r["cpu_s"] - base, r["bytes"], per_page))


if __name__ == "__main__":
    main()
