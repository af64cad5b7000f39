"""`faep serve --http` with a token (README, viewer/README.md): the session list (/), the viewer
page (/view), /sessions.json and the WebSocket (/ws) answer 401 to a missing or wrong token and
serve the right one, given as ?token= or as `Authorization: Bearer`; without a token on the server
they need none. No browser: plain HTTP from the standard library."""
import argparse
import base64
import http.client
import os
import sys
import tempfile
import urllib.parse

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import serve_http  # noqa: E402

TOKEN = "s3cret-token-for-the-test"


def get(base, path, headers=None, upgrade=False):
    u = urllib.parse.urlparse(base)
    conn = http.client.HTTPConnection(u.hostname, u.port, timeout=10)
    h = dict(headers or {})
    if upgrade:
        h.update({"Connection": "Upgrade", "Upgrade": "websocket", "Sec-WebSocket-Version": "13",
                  "Sec-WebSocket-Key": base64.b64encode(os.urandom(16)).decode()})
    conn.request("GET", path, headers=h)
    r = conn.getresponse()
    status = r.status
    conn.close()
    return status


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--faep", required=True)
    a = ap.parse_args()
    failures = []

    def expect(what, got, want):
        print("%-60s %s" % (what, got))
        if got != want:
            failures.append("%s: HTTP %s, expected %s" % (what, got, want))

    with tempfile.TemporaryDirectory() as tmp:
        token_file = os.path.join(tmp, "token")
        with open(token_file, "w") as f:
            f.write(TOKEN + "\n")
        proc, _, base = serve_http.start_serve(a.faep, ["--token-file", token_file])
        try:
            for path in ("/", "/view", "/sessions.json"):
                expect("GET %s without a token" % path, get(base, path), 401)
                expect("GET %s?token=wrong" % path, get(base, path + "?token=wrong"), 401)
                expect("GET %s with a wrong Bearer" % path, get(base, path, {"Authorization": "Bearer wrong"}), 401)
                expect("GET %s?token=<right>" % path, get(base, path + "?token=" + TOKEN), 200)
                expect("GET %s with the right Bearer" % path, get(base, path, {"Authorization": "Bearer " + TOKEN}), 200)
            expect("WebSocket /ws without a token", get(base, "/ws", upgrade=True), 401)
            expect("WebSocket /ws?token=wrong", get(base, "/ws?token=wrong", upgrade=True), 401)
            # The right token passes the guard; with no session yet the upgrade is refused with 404.
            expect("WebSocket /ws?token=<right> (no session yet)", get(base, "/ws?token=" + TOKEN, upgrade=True), 404)
        finally:
            serve_http.stop(proc)
        proc, _, base = serve_http.start_serve(a.faep, env={k: v for k, v in os.environ.items() if k != "FAEP_TOKEN"})
        try:
            expect("GET / on a server without a token", get(base, "/"), 200)
            expect("GET /sessions.json on a server without a token", get(base, "/sessions.json"), 200)
        finally:
            serve_http.stop(proc)
    for f in failures:
        print("FAIL:", f)
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
