#!/usr/bin/env python3
"""Explores a scene through a faep/1 server with the toy vehicle of faep_client.toysim (a small
pure-Python depth camera over the scene's ground truth), in lockstep, until the session ends
(no_frontier, stuck) or the simulated time limit; prints progress and what it did.

    FAEP_BIN=build/bin/faep    # or `faep` once installed
    $FAEP_BIN serve --listen 127.0.0.1:7447 &
    $FAEP_BIN scene-export --scene maze --out /tmp/maze.gt
    python3 clients/python/examples/explore_maze.py --connect 127.0.0.1:7447 --scene-file /tmp/maze.gt

Exit status: 0 when the session ended by itself (no_frontier, stuck) or at the time limit, 1 when
nothing was explored.
"""
import argparse
import os
import sys

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), ".."))
from faep_client import Client  # noqa: E402
from faep_client.toysim import GroundTruth, ToyVehicle, camera_model  # noqa: E402


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--connect", default="127.0.0.1:7447", help="server HOST:PORT")
    ap.add_argument("--scene-file", required=True, help="output of faep scene-export")
    ap.add_argument("--planner", default="classic", help="classic, fuel, faep, nbvp, aeplanner")
    ap.add_argument("--time-limit-s", type=float, default=600.0, help="simulated time limit (s)")
    ap.add_argument("--rate-hz", type=float, default=5.0, help="camera frame rate")
    ap.add_argument("--width", type=int, default=32)
    ap.add_argument("--height", type=int, default=24)
    ap.add_argument("--progress-s", type=float, default=10.0, help="print a progress line every this much simulated time")
    ap.add_argument("--save-map", help="write the final map (.bt) here")
    args = ap.parse_args(argv)

    truth = GroundTruth(args.scene_file)
    cam = camera_model(args.width, args.height)
    host, port = args.connect.rsplit(":", 1)
    with Client(host, int(port)) as client:
        print("server %s, scene %s, planner %s" % (client.server_hello["version"], truth.header["scene"], args.planner))
        session = client.create_session(truth.exploration_box, camera=cam, planner=args.planner,
                                        config={"sensing": {"pixel_skip": 1}})
        session.start()
        vehicle = ToyVehicle(truth, session, cam, rate_hz=args.rate_hz)
        termination, next_print = None, 0.0
        while termination is None:
            reply = vehicle.step()
            termination = reply["termination"]
            if vehicle.t >= next_print:
                print("t=%6.1f s  explored %6.1f m3  frontiers %3d  trajectories %3d" %
                      (vehicle.t, reply["explored_volume_m3"], reply["frontier_count"], vehicle.trajectories),
                      flush=True)
                next_print += args.progress_s
            if termination is None and vehicle.t + vehicle.dt > args.time_limit_s:
                termination = "time_limit"
        stats = session.stats()
        bt = session.get_map()
        if args.save_map:
            with open(args.save_map, "wb") as f:
                f.write(bt)
        session.close()
    print("%s after %.1f s: %d frames, %d trajectories, explored %.1f m3, %d frontiers left, map %d bytes%s" %
          (termination, vehicle.t, vehicle.frames, vehicle.trajectories, stats["explored_volume_m3"],
           stats["frontier_count"], len(bt), ", saved to " + args.save_map if args.save_map else ""))
    return 0 if stats["explored_volume_m3"] > 0 else 1


if __name__ == "__main__":
    sys.exit(main())
