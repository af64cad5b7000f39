"""faep/1 over TCP: newline-delimited JSON, optional raw attachments (see proto-json/PROTOCOL.md)."""
import base64
import collections
import json
import socket

PROTOCOL = "faep/1.1"

try:  # numpy is optional: depth frames may be bytes or numpy arrays.
    import numpy as _np  # noqa: F401
except ImportError:  # pragma: no cover
    _np = None


class FaepError(Exception):
    """An error reply: code (JSON-RPC), cls (stable class name), message, data."""

    def __init__(self, error):
        self.code = error.get("code")
        self.cls = error.get("class")
        self.data = error.get("data", {})
        super().__init__("%s (%s): %s" % (self.cls, self.code, error.get("message")))


class ProtocolViolation(Exception):
    """The connection broke or the server sent something that is not faep/1."""


class Client:
    def __init__(self, host="127.0.0.1", port=7447, token=None, timeout_s=60.0):
        self._sock = socket.create_connection((host, port), timeout=timeout_s)
        self._sock.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)
        self._buf = bytearray()
        self._next_id = 1
        self.pending = collections.deque()  # notifications (and id-less errors) not consumed yet
        hello, _ = self._read()
        if hello.get("method") != "hello":
            raise ProtocolViolation("the server did not greet with hello")
        self.server_hello = hello["params"]
        params = {"protocol": PROTOCOL, "client": "faep-python"}
        if token is not None:
            params["token"] = token
        self.request("hello", params)

    # -- context manager -------------------------------------------------------------------
    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()

    def close(self):
        try:
            self._sock.close()
        except OSError:
            pass

    # -- framing ---------------------------------------------------------------------------
    def _send(self, msg, attachment=None):
        if attachment:
            msg = dict(msg, attachment_bytes=len(attachment))
        data = json.dumps(msg, separators=(",", ":"), allow_nan=False).encode() + b"\n"
        self._sock.sendall(data + bytes(attachment) if attachment else data)

    def _fill(self):
        chunk = self._sock.recv(1 << 16)
        if not chunk:
            raise ProtocolViolation("connection closed by the server")
        self._buf += chunk

    def _read(self):
        while True:
            nl = self._buf.find(b"\n")
            if nl >= 0:
                break
            self._fill()
        msg = json.loads(self._buf[:nl].decode())
        del self._buf[: nl + 1]
        attachment = b""
        n = msg.get("attachment_bytes", 0)
        if n:
            while len(self._buf) < n:
                self._fill()
            attachment = bytes(self._buf[:n])
            del self._buf[:n]
        return msg, attachment

    # -- messages --------------------------------------------------------------------------
    def notify(self, method, params, attachment=None):
        self._send({"method": method, "params": params}, attachment)

    def request(self, method, params=None, attachment=None, with_attachment=False):
        """Sends a request, waits for its reply; returns the result (and the attachment)."""
        rid = self._next_id
        self._next_id += 1
        self._send({"id": rid, "method": method, "params": params or {}}, attachment)
        while True:
            msg, att = self._read()
            if msg.get("id") == rid:
                if "error" in msg:
                    raise FaepError(msg["error"])
                return (msg["result"], att) if with_attachment else msg["result"]
            self.pending.append(msg)

    def next_notification(self):
        """The next notification (blocking)."""
        if self.pending:
            return self.pending.popleft()
        msg, _ = self._read()
        return msg

    def create_session(self, exploration_box, camera=None, config=None, planner="classic", mode="lockstep",
                       sample_rate_hz=20.0, **extra):
        params = {"exploration_box": {"min": list(exploration_box[0]), "max": list(exploration_box[1])},
                  "planner": planner, "mode": mode, "sample_rate_hz": sample_rate_hz}
        if camera is not None:
            params["camera"] = camera
        if config is not None:
            params["config"] = config
        params.update(extra)
        result = self.request("session.create", params)
        return Session(self, result["session"], created=result)

    def resume_session(self, session_id, secret):
        """Takes over a detached session of a crash-safe server (`faep serve --state-dir`): one
        restored after a restart, or left by a connection that vanished, with the secret its
        session.create returned (Session.secret). Returns its Session, whose
        `resumed` holds the reply (state, frames, last_stamp, explored_volume_m3: where the server's
        copy ends, so the caller knows what to send again). Raises FaepError with cls
        session_not_found when the server has no such session or the secret is wrong, wrong_state
        when a live connection (this one included) owns it."""
        if not isinstance(session_id, str) or not session_id:
            raise ValueError("session_id: expected a non-empty string such as 's1', got %r" % (session_id,))
        if not isinstance(secret, str) or not secret:
            raise ValueError("secret: expected the non-empty string session.create returned, got %r" % (secret,))
        result = self.request("session.resume", {"session": session_id, "secret": secret})
        return Session(self, result["session"], resumed=result, secret=secret)

    def sessions(self):
        return self.request("session.list")["sessions"]


def _depth_bytes(depth, encoding):
    if _np is not None and isinstance(depth, _np.ndarray):
        dtype = "<u2" if encoding == "16UC1" else "<f4"
        return _np.ascontiguousarray(depth, dtype=dtype).tobytes(), depth.shape[1], depth.shape[0]
    return bytes(depth), None, None


class Session:
    """One exploration session on the server (its own map and planner)."""

    def __init__(self, client, session_id, created=None, resumed=None, secret=None):
        self.client = client
        self.id = session_id
        # What session.resume needs besides the id (from session.create's reply).
        self.secret = secret if secret is not None else (created or {}).get("secret")
        self.created = created  # session.create's reply (None for a resumed session)
        self.resumed = resumed  # session.resume's reply (None for a created session)
        self.trajectory_log = []  # every trajectory notification received, in order
        self.status_log = []

    def _call(self, method, params=None, attachment=None, with_attachment=False):
        p = {"session": self.id}
        p.update(params or {})
        out = self.client.request(method, p, attachment, with_attachment)
        self._absorb()
        return out

    def _absorb(self):
        keep = collections.deque()
        while self.client.pending:
            m = self.client.pending.popleft()
            params = m.get("params", {})
            if m.get("method") == "trajectory" and params.get("session") == self.id:
                self.trajectory_log.append(params)
            elif m.get("method") == "status" and params.get("session") == self.id:
                self.status_log.append(params)
            else:
                keep.append(m)
        self.client.pending.extend(keep)

    def start(self):
        return self._call("explore.start")

    def stop(self):
        return self._call("explore.stop")

    def close(self):
        return self._call("session.close")

    def send_odometry(self, stamp, position, yaw, velocity=(0, 0, 0), acceleration=(0, 0, 0), yaw_rate=0.0, wait=False,
                      trajectory_received=None):
        """trajectory_received: (id, stamp) of the newest trajectory read and the vehicle's clock when
        it was read; live sessions size their delivery time from it (PROTOCOL.md, odometry)."""
        params = {"session": self.id, "stamp": stamp, "position": list(position), "velocity": list(velocity),
                  "acceleration": list(acceleration), "yaw": yaw, "yaw_rate": yaw_rate}
        if trajectory_received is not None:
            params["trajectory_received"] = {"id": int(trajectory_received[0]), "stamp": float(trajectory_received[1])}
        if wait:
            return self._call("odometry", params)
        self.client.notify("odometry", params)
        return None

    def send_depth(self, stamp, position, depth, width=None, height=None, orientation=None, rotation=None,
                   encoding="16UC1", use_base64=False):
        """depth: raw little-endian bytes or a numpy array (height x width). Pose of the camera
        in world: position + orientation [w, x, y, z] or rotation (9 numbers, row-major)."""
        data, w, h = _depth_bytes(depth, encoding)
        pose = {"position": list(position)}
        if rotation is not None:
            pose["rotation"] = list(rotation)
        else:
            pose["orientation"] = list(orientation if orientation is not None else (1, 0, 0, 0))
        params = {"stamp": stamp, "pose": pose, "encoding": encoding, "width": width or w, "height": height or h}
        if use_base64:
            params["data"] = base64.b64encode(data).decode()
            return self._call("frame.depth", params)
        return self._call("frame.depth", params, attachment=data)

    def send_points(self, stamp, origin, points):
        return self._call("frame.points", {"stamp": stamp, "origin": list(origin), "points": [list(p) for p in points]})

    def get_map(self):
        """The map as OctoMap .bt bytes."""
        _, data = self._call("map.get", with_attachment=True)
        return data

    def frontiers(self):
        return self._call("frontiers.get")

    def stats(self):
        return self._call("stats")

    def trajectories(self):
        """Yields and forgets the trajectories received so far."""
        while self.trajectory_log:
            yield self.trajectory_log.pop(0)
