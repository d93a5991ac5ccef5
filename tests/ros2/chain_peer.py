"""Cyclone DDS peer for the chain `ros2 sim` → `/points`, `/camera/depth/points`, `/odom` →
`ros2 bridge` → `/cmd_vel` → `ros2 sim`: plays the user (/joy: stick forward-left, the button
pressed once at 1 s) and the autonomy (/cmd_vel_nav) for 6 s, reads the doorway goal on
/goal_pose, and prints the bridge's modes, its last diagnostics, the doorway states it
reported, the goals (with the chair's odometry pose at each) and the chair's last odometry
speed as one JSON object.
"""
import json
import math
import time

from cyclonedds.core import Policy, Qos
from cyclonedds.domain import DomainParticipant
from cyclonedds.pub import DataWriter
from cyclonedds.sub import DataReader
from cyclonedds.topic import Topic
from cyclonedds.util import duration
from cyclonedds.internal import InvalidSample
import ros2_msgs as m

q = Qos(Policy.Reliability.Reliable(duration(seconds=1)), Policy.History.KeepLast(100))
dp = DomainParticipant(0)
joy = DataWriter(dp, Topic(dp, "rt/joy", m.Joy), qos=q)
nav = DataWriter(dp, Topic(dp, "rt/cmd_vel_nav", m.Twist), qos=q)
diag = DataReader(dp, Topic(dp, "rt/blendchair/diagnostics", m.String), qos=q)
odom = DataReader(dp, Topic(dp, "rt/odom", m.Odometry), qos=q)
goal = DataReader(dp, Topic(dp, "rt/goal_pose", m.PoseStamped), qos=q)
t0 = time.monotonic()
modes, doorway, last, odom_v, pose = {}, {}, None, None, None
goals = []
press = None
while time.monotonic() - t0 < 6.0:
    t = time.monotonic() - t0
    down = 1.0 < t < 1.2
    if down and press is None:
        press = t
    joy.write(m.Joy(axes=[0.3, 0.7], buttons=[1 if down else 0]))
    nav.write(m.Twist(m.Vector3(0.5, 0.0, 0.0), m.Vector3(0.0, 0.0, -0.2)))
    for d in diag.take(N=100):
        if not isinstance(d, InvalidSample):
            last = json.loads(d.data)
            modes[last["mode"]] = modes.get(last["mode"], 0) + 1
            s = last["doorway"]["state"]
            doorway[s] = doorway.get(s, 0) + 1
    for o in odom.take(N=100):
        if not isinstance(o, InvalidSample):
            odom_v = o.twist.twist.linear.x
            p = o.pose.pose
            pose = [p.position.x, p.position.y, 2.0 * math.atan2(p.orientation.z, p.orientation.w)]
    for g in goal.take(N=100):
        if not isinstance(g, InvalidSample):
            p = g.pose
            goals.append({
                "t": time.monotonic() - t0,
                "stamp": g.header.stamp.sec + g.header.stamp.nanosec * 1e-9,
                "frame": g.header.frame_id,
                "x": p.position.x, "y": p.position.y, "z": p.position.z,
                "yaw": 2.0 * math.atan2(p.orientation.z, p.orientation.w),
                "chair": pose,
            })
    time.sleep(0.02)
print(json.dumps({"modes": modes, "doorway": doorway, "last": last, "odom_v": odom_v,
                  "press": press, "goals": goals}))
