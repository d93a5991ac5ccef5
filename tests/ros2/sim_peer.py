"""Cyclone DDS peer for `blendchair ros2 sim`: drives the chair through /cmd_vel and reads
/odom, /clock, /points, the IR ranges and /tf back. Prints one JSON object.

    python sim_peer.py --v 0.4 --omega 0.3 --drive 3.0 --after 1.5
"""
import argparse
import json
import math
import sys
import time

from cyclonedds.core import Qos, Policy
from cyclonedds.domain import DomainParticipant
from cyclonedds.internal import InvalidSample
from cyclonedds.pub import DataWriter
from cyclonedds.sub import DataReader
from cyclonedds.topic import Topic
from cyclonedds.util import duration

import ros2_msgs as m


def valid(samples):
    # A writer that leaves (unregisters) is reported as an InvalidSample, not data.
    return [x for x in samples if not isinstance(x, InvalidSample)]

ap = argparse.ArgumentParser()
ap.add_argument("--v", type=float, required=True)
ap.add_argument("--omega", type=float, required=True)
ap.add_argument("--drive", type=float, required=True, help="seconds of /cmd_vel at 20 Hz")
ap.add_argument("--after", type=float, required=True, help="seconds of listening after")
ap.add_argument("--wait", type=float, default=20.0, help="seconds to wait for the sim")
args = ap.parse_args()

reliable = Qos(Policy.Reliability.Reliable(duration(seconds=1)), Policy.History.KeepLast(50))
dp = DomainParticipant(0)
cmd = DataWriter(dp, Topic(dp, "rt/cmd_vel", m.Twist), qos=reliable)
odom = DataReader(dp, Topic(dp, "rt/odom", m.Odometry), qos=reliable)
clock = DataReader(dp, Topic(dp, "rt/clock", m.Clock), qos=reliable)
points = DataReader(dp, Topic(dp, "rt/points", m.PointCloud2), qos=reliable)
tf = DataReader(dp, Topic(dp, "rt/tf", m.TFMessage), qos=reliable)
ranges = [DataReader(dp, Topic(dp, f"rt/ir/range_{i}", m.Range), qos=reliable) for i in range(6)]

out = {"odom": [], "clock": [], "clouds": [], "ranges": [[] for _ in range(6)], "tf": 0}


def collect(phase):
    for o in valid(odom.take(N=1000)):
        p, tw = o.pose.pose, o.twist.twist
        out["odom"].append({
            "phase": phase, "wall": time.monotonic(),
            "stamp": o.header.stamp.sec + o.header.stamp.nanosec * 1e-9,
            "frame": o.header.frame_id, "child": o.child_frame_id,
            "x": p.position.x, "y": p.position.y,
            "qz": p.orientation.z, "qw": p.orientation.w,
            "v": tw.linear.x, "omega": tw.angular.z,
        })
    for c in valid(clock.take(N=1000)):
        out["clock"].append(c.clock.sec + c.clock.nanosec * 1e-9)
    for c in valid(points.take(N=100)):
        out["clouds"].append({"width": c.width, "frame": c.header.frame_id,
                              "step": c.point_step, "bytes": len(c.data)})
    for i, r in enumerate(ranges):
        for s in valid(r.take(N=1000)):
            # JSON has no inf/NaN: REP 117's ±inf (and a lost sample's NaN) as strings.
            out["ranges"][i].append(s.range if math.isfinite(s.range) else str(s.range))
    out["tf"] += len(valid(tf.take(N=1000)))


# Wait until the sim is there (its /clock arrives).
t0 = time.monotonic()
while not out["clock"]:
    collect("wait")
    if time.monotonic() - t0 > args.wait:
        print(json.dumps({"error": "no /clock from the sim"}))
        sys.exit(1)
    time.sleep(0.02)
out["drive_start"] = time.monotonic()
while time.monotonic() - out["drive_start"] < args.drive:
    cmd.write(m.Twist(m.Vector3(args.v, 0.0, 0.0), m.Vector3(0.0, 0.0, args.omega)))
    collect("drive")
    time.sleep(0.05)
out["drive_end"] = time.monotonic()
while time.monotonic() - out["drive_end"] < args.after:
    collect("after")
    time.sleep(0.02)
print(json.dumps(out))
