"""Cyclone DDS peer for `blendchair ros2 bridge`: publishes /scan (a wall on the chair's
left), /joy and /cmd_vel_nav through a list of phases, then lets /joy go silent, then
/scan; records every /cmd_vel and diagnostic it receives with its arrival time. Prints one
JSON object; the Rust test checks it against `blend()`.

    python bridge_peer.py --wall-left 1.0
"""
import argparse
import json
import math
import sys
import threading
import time

from cyclonedds.core import Policy, Qos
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
ap.add_argument("--wall-left", type=float, default=1.0, help="y of a wall on the left, m")
ap.add_argument("--phase", type=float, default=0.8, help="seconds per input phase")
ap.add_argument("--wait", type=float, default=20.0)
args = ap.parse_args()

# (stick x, stick y) in joy_node's convention (x left positive), the plan's (v, ω).
PHASES = [
    ((0.6, 0.8), (0.5, -0.3)),
    ((-0.4, 0.5), (0.4, 0.25)),
    ((0.0, 1.0), (0.6, 0.0)),
    ((0.9, 0.3), (0.3, 0.4)),
]

reliable = Qos(Policy.Reliability.Reliable(duration(seconds=1)), Policy.History.KeepLast(100))
dp = DomainParticipant(0)
joy_w = DataWriter(dp, Topic(dp, "rt/joy", m.Joy), qos=reliable)
nav_w = DataWriter(dp, Topic(dp, "rt/cmd_vel_nav", m.Twist), qos=reliable)
scan_w = DataWriter(dp, Topic(dp, "rt/scan", m.LaserScan), qos=reliable)
cmd_r = DataReader(dp, Topic(dp, "rt/cmd_vel", m.Twist), qos=reliable)
diag_r = DataReader(dp, Topic(dp, "rt/blendchair/diagnostics", m.String), qos=reliable)

N = 361
INC = math.pi / (N - 1)
ranges = []
for i in range(N):
    a = -math.pi / 2 + i * INC
    s = math.sin(a)
    ranges.append(args.wall_left / s if s > 0.05 else math.inf)
scan = m.LaserScan(header=m.Header(frame_id="base_link"), angle_min=-math.pi / 2,
                   angle_max=math.pi / 2, angle_increment=INC, range_min=0.05,
                   range_max=20.0, ranges=ranges)

state = {"scan": True, "joy": None, "nav": None, "stop": False}
log = {"cmd": [], "diag": [], "events": []}
lock = threading.Lock()


def event(name, **kw):
    with lock:
        log["events"].append(dict(name=name, t=time.monotonic(), **kw))


def publisher():
    # 50 Hz: faster than the bridge's 20 Hz control, as joy_node's autorepeat and a scanner.
    while not state["stop"]:
        if state["scan"]:
            scan_w.write(scan)
            with lock:
                log["last_scan"] = time.monotonic()
        j = state["joy"]
        if j is not None:
            joy_w.write(m.Joy(header=m.Header(frame_id="joy"), axes=list(j[0]), buttons=[j[1]]))
            with lock:
                log["last_joy"] = time.monotonic()
        n = state["nav"]
        if n is not None:
            nav_w.write(m.Twist(m.Vector3(n[0], 0.0, 0.0), m.Vector3(0.0, 0.0, n[1])))
        time.sleep(0.02)


def reader():
    while not state["stop"]:
        now = time.monotonic()
        with lock:
            for c in valid(cmd_r.take(N=100)):
                log["cmd"].append({"t": now, "v": c.linear.x, "omega": c.angular.z})
            for d in valid(diag_r.take(N=100)):
                log["diag"].append({"t": now, "d": json.loads(d.data)})
        time.sleep(0.002)


threads = [threading.Thread(target=publisher), threading.Thread(target=reader)]
for th in threads:
    th.start()
try:
    # Wait for the bridge: its /cmd_vel arrives.
    t0 = time.monotonic()
    while not log["cmd"]:
        if time.monotonic() - t0 > args.wait:
            print(json.dumps({"error": "no /cmd_vel from the bridge"}))
            sys.exit(1)
        time.sleep(0.02)
    # Press the assistance button (down, then up), stick centred.
    state["joy"] = ((0.0, 0.0), 1)
    time.sleep(0.2)
    state["joy"] = ((0.0, 0.0), 0)
    time.sleep(0.2)
    for k, (stick, nav) in enumerate(PHASES):
        event("phase", k=k, stick=stick, nav=nav)
        state["nav"] = nav
        state["joy"] = (stick, 0)
        time.sleep(args.phase)
    event("phases_end")
    # /joy goes silent (the plan and the scan go on).
    state["joy"] = None
    time.sleep(0.05)
    with lock:
        log["joy_silent_from"] = log["last_joy"]
    time.sleep(1.2)
    # /joy back (stick forward), then the scan goes silent.
    state["joy"] = ((0.0, 1.0), 0)
    time.sleep(0.6)
    event("joy_back_end")
    state["scan"] = False
    time.sleep(0.05)
    with lock:
        log["scan_silent_from"] = log["last_scan"]
    time.sleep(1.2)
finally:
    state["stop"] = True
    for th in threads:
        th.join()
log["phases"] = [{"stick": s, "nav": n} for s, n in PHASES]
log["wall_left"] = args.wall_left
print(json.dumps(log))
