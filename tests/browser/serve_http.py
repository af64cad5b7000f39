"""Starts and stops `faep serve --listen 127.0.0.1:0 --http 127.0.0.1:0` for the tests and the viewer
benchmark: reads the two addresses the server prints first on stdout (README, `faep serve --help`)."""
import re
import subprocess
import time


def start_serve(faep, extra=(), env=None, timeout_s=30):
    """Returns (process, "127.0.0.1:PORT" of the protocol, "http://127.0.0.1:PORT/" of the viewer)."""
    args = [faep, "serve", "--listen", "127.0.0.1:0", "--http", "127.0.0.1:0", "--log-level", "warn"] + list(extra)
    proc = subprocess.Popen(args, stdout=subprocess.PIPE, stderr=subprocess.DEVNULL, text=True, env=env)
    listen = http = None
    deadline = time.time() + timeout_s
    while time.time() < deadline and (listen is None or http is None):
        line = proc.stdout.readline()
        if not line:
            break
        m = re.match(r"listening (127\.0\.0\.1:\d+)", line)
        if m:
            listen = m.group(1)
        m = re.match(r"http (http://127\.0\.0\.1:\d+/)", line)
        if m:
            http = m.group(1)
    if listen is None or http is None:
        stop(proc)
        raise SystemExit("faep serve --http printed no addresses (listening %s, http %s)" % (listen, http))
    return proc, listen, http


def stop(proc, timeout_s=20):
    """SIGTERM (a graceful stop), then SIGKILL when it does not end in time."""
    if proc.poll() is not None:
        return proc.returncode
    proc.terminate()
    try:
        return proc.wait(timeout=timeout_s)
    except subprocess.TimeoutExpired:
        proc.kill()
        return proc.wait()
