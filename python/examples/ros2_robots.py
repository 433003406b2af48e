#!/usr/bin/env python3
"""Stand-in robots for `auxlayer node physical SCENARIO --ros2 --robots external`.

Each robot of a unicycle scenario (`[dynamics] kind = "unicycle"`) is simulated here and
speaks ROS 2 over rmw_zenoh, as `rmw_zenoh_cpp` does (ros2/rmw_zenoh, docs/design.md):
a node token and, per robot, a publisher of `/robot<i>/pose` (geometry_msgs/msg/Pose2D)
and a subscription to `/robot<i>/cmd_vel` (geometry_msgs/msg/Twist), each with its
liveliness token; every put carries the 33-byte attachment (sequence number, source
time, GID). A robot starts on its circle at the scenario's `physical.initial`, holds the
last command `(v = linear.x, w = angular.z)` and integrates the unicycle exactly over
each step (an arc), in run time (`--time-scale`: seconds of run time per second of wall
time, as `[network] time_scale`).

    python3 python/examples/ros2_robots.py scenarios/lab-khepera.toml --connect tcp/127.0.0.1:7447

Needs `eclipse-zenoh` (pip). Faults for tests: `--stop ROBOT@T` (no report after run
time T), `--nan ROBOT@T` (NaN headings from T on), `--wrong-id ROBOT=ID[@T]` (reports as
robot ID, from run time T on), `--odometry` (reports as nav_msgs/msg/Odometry on `/robot<i>/odom`).
A robot stops when its commands stop (`--cmd-timeout`). With `--out FILE` it writes, at the end, the final poses, the positions
it reported, the measured command latency and the counts as JSON.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import struct
import sys
import threading
import time
import tomllib
from typing import Dict, List, Optional, Tuple

import zenoh

CDR_HEADER = b"\x00\x01\x00\x00"
POSE2D_HASH = "RIHS01_d68efa5b46e70f7b16ca23085474fdac5a44b638783ec42f661da64da4724ccc"
TWIST_HASH = "RIHS01_9c45bf16fe0983d80e3cfe750d6835843d265a9a6c46bd2e609fcddde6fb8d2a"
ODOMETRY_HASH = "RIHS01_3cc97dc7fb7502f8714462c526d369e35b603cfc34d946e3f2eda2766dfec6e0"
QOS = ":2:,10:,:,:,,"  # reliable, volatile, keep last 10 (rmw_zenoh's compact form)


def mangle(s: str) -> str:
    return s.replace("/", "%")


class Publisher:
    """An rmw_zenoh publisher: its key, its token and its attachment."""

    def __init__(self, session, domain: int, zid: str, pid: int, node: str, topic: str,
                 dds: str, type_hash: str):
        self.key = f"{domain}/{topic.strip('/')}/{dds}/{type_hash}"
        token = (f"@ros2_lv/{domain}/{zid}/0/{pid}/MP/%/%/{node}/{mangle(topic)}/{dds}/"
                 f"{type_hash}/{QOS}")
        self.token = session.liveliness().declare_token(token)
        self.pub = session.declare_publisher(self.key)
        # Any 16 constant bytes do as a GID; rmw_zenoh hashes the token.
        self.gid = (abs(hash(token)).to_bytes(16, "little", signed=False) + bytes(16))[:16]
        self.seq = 0

    def put(self, payload: bytes) -> None:
        self.seq += 1
        att = struct.pack("<qqB", self.seq, time.time_ns(), 16) + self.gid
        self.pub.put(payload, attachment=att)


class Robot:
    def __init__(self, i: int, radius: float, x0: float):
        self.i = i
        self.r = radius
        self.px, self.py = radius * math.cos(x0), radius * math.sin(x0)
        self.th = x0 + math.pi / 2
        self.v = 0.0
        self.w = 0.0
        self.commands = 0
        self.latency_ns: List[int] = []
        self.published: List[List[float]] = []

    def step(self, dt: float) -> None:
        """Exact unicycle motion over `dt` with `(v, w)` held."""
        v, w = self.v, self.w
        if abs(w) > 1e-12:
            self.px += v / w * (math.sin(self.th + w * dt) - math.sin(self.th))
            self.py += v / w * (-math.cos(self.th + w * dt) + math.cos(self.th))
        else:
            self.px += v * dt * math.cos(self.th)
            self.py += v * dt * math.sin(self.th)
        self.th += w * dt

    def pose(self) -> bytes:
        return CDR_HEADER + struct.pack("<3d", self.px, self.py, math.fmod(self.th, 2 * math.pi))


def odometry_cdr(i: int, px: float, py: float, th: float, stamp_ns: int) -> bytes:
    """nav_msgs/msg/Odometry as CDR: the header (stamp, frame `odom`), the child frame
    `robot<i>`, the pose (the heading as a rotation about z), zero twist and covariances."""
    body = bytearray()

    def align(n: int) -> None:
        body.extend(b"\x00" * ((n - len(body) % n) % n))

    def string(s: str) -> None:
        align(4)
        b = s.encode() + b"\x00"
        body.extend(struct.pack("<I", len(b)) + b)

    body.extend(struct.pack("<iI", stamp_ns // 10**9, stamp_ns % 10**9))
    string("odom")
    string(f"robot{i}")
    align(8)
    body.extend(struct.pack("<7d", px, py, 0.0, 0.0, 0.0, math.sin(th / 2), math.cos(th / 2)))
    body.extend(struct.pack("<36d", *([0.0] * 36)))
    body.extend(struct.pack("<6d", *([0.0] * 6)))
    body.extend(struct.pack("<36d", *([0.0] * 36)))
    return CDR_HEADER + bytes(body)


def parse_at(items: List[str], sep: str) -> Dict[int, float]:
    out = {}
    for it in items:
        a, _, b = it.partition(sep)
        if not b:
            raise SystemExit(f"{it!r}: expected ROBOT{sep}VALUE")
        out[int(a)] = float(b)
    return out


def main(argv: Optional[List[str]] = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("scenario")
    ap.add_argument("--connect", required=True, help="zenoh endpoint of the run's router, e.g. tcp/127.0.0.1:7447")
    ap.add_argument("--domain", type=int, default=0)
    ap.add_argument("--rate", type=float, default=100.0, help="pose reports per second of wall time (default 100)")
    ap.add_argument("--time-scale", type=float, default=1.0)
    ap.add_argument("--duration", type=float, default=None, help="seconds of wall time (default: until the run's cmd_vel stops for 3 s)")
    ap.add_argument("--stop", action="append", default=[], metavar="ROBOT@T")
    ap.add_argument("--nan", action="append", default=[], metavar="ROBOT@T")
    ap.add_argument("--wrong-id", action="append", default=[], metavar="ROBOT=ID[@T]")
    ap.add_argument("--cmd-timeout", type=float, default=0.5,
                    help="a robot stops when no command came for this many seconds of wall time (default 0.5)")
    ap.add_argument("--odometry", action="store_true",
                    help="report nav_msgs/msg/Odometry on /robot<i>/odom instead of Pose2D on /robot<i>/pose")
    ap.add_argument("--out", default=None)
    a = ap.parse_args(argv)

    with open(a.scenario, "rb") as f:
        sc = tomllib.load(f)
    radii = sc["dynamics"]["radii"]
    initial = sc["physical"]["initial"]
    stop, nan = parse_at(a.stop, "@"), parse_at(a.nan, "@")
    # ROBOT=ID: from the start; ROBOT=ID@T: from run time T on.
    wrong: Dict[int, Tuple[int, float]] = {}
    for it in a.wrong_id:
        robot, _, rest = it.partition("=")
        rid, _, at = rest.partition("@")
        if not rid:
            raise SystemExit(f"{it!r}: expected ROBOT=ID or ROBOT=ID@T")
        wrong[int(robot)] = (int(rid), float(at) if at else 0.0)

    conf = zenoh.Config()
    conf.insert_json5("mode", '"client"')
    conf.insert_json5("connect/endpoints", json.dumps([a.connect]))
    conf.insert_json5("scouting/multicast/enabled", "false")
    session = None
    t0 = time.monotonic()
    while session is None:
        try:
            session = zenoh.open(conf)
        except Exception:
            if time.monotonic() - t0 > 60:
                print(f"robots: cannot reach {a.connect}", file=sys.stderr)
                return 1
            time.sleep(0.1)
    zid = str(session.info.zid())
    node = "auxlayer_robots"
    node_token = session.liveliness().declare_token(f"@ros2_lv/{a.domain}/{zid}/0/0/NN/%/%/{node}")
    robots = [Robot(i + 1, r, x) for i, (r, x) in enumerate(zip(radii, initial))]
    lock = threading.Lock()
    last_cmd = [time.monotonic()]
    pubs, subs, tokens, wrong_pubs = [], [], [], {}
    for rb in robots:
        rid = rb.i
        if rb.i in wrong:
            wid = wrong[rb.i][0]
            leaf, dds, h = (("odom", "nav_msgs::msg::dds_::Odometry_", ODOMETRY_HASH) if a.odometry
                            else ("pose", "geometry_msgs::msg::dds_::Pose2D_", POSE2D_HASH))
            wrong_pubs[rb.i] = Publisher(session, a.domain, zid, 100 + rb.i, node, f"/robot{wid}/{leaf}", dds, h)
        if a.odometry:
            pubs.append(Publisher(session, a.domain, zid, 2 * rb.i - 1, node, f"/robot{rid}/odom",
                                  "nav_msgs::msg::dds_::Odometry_", ODOMETRY_HASH))
        else:
            pubs.append(Publisher(session, a.domain, zid, 2 * rb.i - 1, node, f"/robot{rid}/pose",
                                  "geometry_msgs::msg::dds_::Pose2D_", POSE2D_HASH))
        topic = f"/robot{rb.i}/cmd_vel"
        tokens.append(session.liveliness().declare_token(
            f"@ros2_lv/{a.domain}/{zid}/0/{2 * rb.i}/MS/%/%/{node}/{mangle(topic)}/"
            f"geometry_msgs::msg::dds_::Twist_/{TWIST_HASH}/{QOS}"))

        def on_cmd(s, rb=rb):
            data = s.payload.to_bytes()
            lin_x, _, _, _, _, ang_z = struct.unpack_from("<6d", data, 4)
            now = time.time_ns()
            att = s.attachment.to_bytes() if s.attachment is not None else b""
            with lock:
                rb.v, rb.w = lin_x, ang_z
                rb.commands += 1
                if len(att) == 33:
                    rb.latency_ns.append(now - struct.unpack_from("<q", att, 8)[0])
                last_cmd[0] = time.monotonic()

        subs.append(session.declare_subscriber(f"{a.domain}/robot{rb.i}/cmd_vel/geometry_msgs::msg::dds_::Twist_/*", on_cmd))

    dt_wall = 1.0 / a.rate
    started = None
    t_run = 0.0
    wall0 = time.monotonic()
    next_t = wall0
    prev = wall0
    while True:
        now = time.monotonic()
        with lock:
            moving = any(rb.commands for rb in robots)
            if moving and started is None:
                started = now
            if started is not None:
                t_run += (now - prev) * a.time_scale
                if now - last_cmd[0] > a.cmd_timeout:
                    # Commands stopped: the robot stops, as a robot base does.
                    for rb in robots:
                        rb.v = rb.w = 0.0
                for rb in robots:
                    rb.step((now - prev) * a.time_scale)
            prev = now
            for rb, p in zip(robots, pubs):
                if rb.i in stop and t_run >= stop[rb.i]:
                    continue
                if rb.i in wrong and t_run >= wrong[rb.i][1]:
                    # Reports under another robot's number.
                    p = wrong_pubs[rb.i]
                if rb.i in nan and t_run >= nan[rb.i]:
                    p.put(CDR_HEADER + struct.pack("<3d", rb.px, rb.py, float("nan")))
                    continue
                if a.odometry:
                    p.put(odometry_cdr(rb.i, rb.px, rb.py, rb.th, time.time_ns()))
                else:
                    p.put(rb.pose())
                rb.published.append([rb.px, rb.py])
        if a.duration is not None and now - wall0 > a.duration:
            break
        if started is not None and now - last_cmd[0] > 3.0:
            break
        next_t += dt_wall
        time.sleep(max(0.0, next_t - time.monotonic()))

    with lock:
        report = {
            "robots": [
                {"robot": rb.i, "px": rb.px, "py": rb.py, "theta": rb.th, "x": rb.th - math.pi / 2,
                 "commands": rb.commands,
                 "latency_ns": sorted(rb.latency_ns), "published": rb.published}
                for rb in robots
            ],
            "t_run": t_run,
            "rate": a.rate,
        }
    for s in subs:
        s.undeclare()
    del node_token, tokens
    session.close()
    if a.out:
        with open(a.out, "w") as f:
            json.dump(report, f)
    for rb in report["robots"]:
        print(f"robot {rb['robot']}: p = ({rb['px']:.4f}, {rb['py']:.4f}), {rb['commands']} commands", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
