"""Client of the faep/1 exploration planning protocol (standard library only).

    from faep_client import Client
    with Client("127.0.0.1", 7447) as c:
        s = c.create_session(exploration_box=((-4, -4, 0), (4, 4, 2)))
        s.start()
        s.send_odometry(0.0, (0, 0, 1), yaw=0.0)
        reply = s.send_depth(0.0, (0, 0, 1), depth_bytes, width=640, height=480,
                             rotation=[...9 numbers...])
        for traj in s.trajectories(): ...

    # crash-safe servers (faep serve --state-dir): a new connection takes a detached session over
    with Client("127.0.0.1", 7447) as c:
        s = c.resume_session(session_id, secret)  # both from the Session that created it: .id, .secret
        print(s.resumed["frames"], s.resumed["last_stamp"])
"""
from .client import Client, FaepError, ProtocolViolation, Session, PROTOCOL

__all__ = ["Client", "FaepError", "ProtocolViolation", "Session", "PROTOCOL"]
