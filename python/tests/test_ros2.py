"""`--ros2`: a zenoh client (eclipse-zenoh, client mode) joins a networked run through
its router and speaks rmw_zenoh's format as ros2/rmw_zenoh documents it (keys
`<domain>/<topic>/<pkg>::msg::dds_::<Type>_/<hash>`, the 33-byte attachment, the
liveliness tokens under `@ros2_lv/<domain>/`): it lists the topics and their types as
`ros2 topic list -t` would, subscribes to the data keys, checks the attachments
(sequence numbers one more per message of a publisher, a constant GID per publisher)
and decodes the payloads with `rosbags`' CDR reader, against the run's own
`trajectory.csv` and `events.csv`."""

from __future__ import annotations

import csv
import json
import math
import pathlib
import socket
import struct
import sys
import subprocess
import threading
import time
from typing import Dict, List, Tuple

import pytest

from conftest import SCENARIOS

zenoh = pytest.importorskip("zenoh")
rosbags_typesys = pytest.importorskip("rosbags.typesys")

ROBOTS = SCENARIOS / "paper-robots-attack.toml"
T_END = 10.0
TIME_SCALE = 2.0

EVENT_MSG = "float64 t\nstring layer\nuint32 agent\nuint64 sequence\n"
PUBLISHED = {
    # topic: (type, node)
    "/auxlayer/physical/state": ("std_msgs/msg/Float64MultiArray", "auxlayer_physical"),
    "/auxlayer/physical/internal": ("std_msgs/msg/Float64MultiArray", "auxlayer_physical"),
    "/auxlayer/extra": ("std_msgs/msg/Float64MultiArray", "auxlayer_physical"),
    "/auxlayer/attack": ("std_msgs/msg/Float64MultiArray", "auxlayer_physical"),
    "/auxlayer/auxiliary/state": ("std_msgs/msg/Float64MultiArray", "auxlayer_auxiliary"),
    "/auxlayer/auxiliary/internal": ("std_msgs/msg/Float64MultiArray", "auxlayer_auxiliary"),
    "/auxlayer/events": ("auxlayer_msgs/msg/Event", None),
    "/robot1/pose": ("geometry_msgs/msg/Pose2D", "auxlayer_physical"),
    "/robot2/pose": ("geometry_msgs/msg/Pose2D", "auxlayer_physical"),
    "/robot3/pose": ("geometry_msgs/msg/Pose2D", "auxlayer_physical"),
}


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def typestore():
    ts = rosbags_typesys.get_typestore(rosbags_typesys.Stores.ROS2_JAZZY)
    ts.register(rosbags_typesys.get_types_from_msg(EVENT_MSG, "auxlayer_msgs/msg/Event"))
    return ts


def ros_type(dds: str) -> str:
    """`pkg::msg::dds_::Type_` as `pkg/msg/Type` (rmw_zenoh's graph cache does the same)."""
    assert dds.endswith("_") and "::dds_::" in dds, dds
    ns, ty = dds[:-1].split("::dds_::")
    return ns.replace("::", "/") + "/" + ty


def demangle(s: str) -> str:
    return s.replace("%", "/")


def parse_token(key: str) -> dict:
    """A liveliness token: @ros2_lv/<domain>/<zid>/<nid>/<id>/<kind>/<enclave>/<ns>/<node>
    [/<topic>/<type>/<hash>/<qos>]."""
    p = key.split("/")
    assert p[0] == "@ros2_lv", key
    tok = {"domain": int(p[1]), "zid": p[2], "nid": p[3], "id": p[4], "kind": p[5],
           "enclave": demangle(p[6]), "namespace": demangle(p[7]), "node": demangle(p[8])}
    if tok["kind"] == "NN":
        assert len(p) == 9, key
    else:
        assert len(p) == 13, key
        tok.update(topic=demangle(p[9]), type=ros_type(demangle(p[10])), hash=demangle(p[11]), qos=p[12])
    return tok


def client(port: int, deadline: float):
    """A zenoh session in client mode on the run's router, once it is up."""
    conf = zenoh.Config()
    conf.insert_json5("mode", '"client"')
    conf.insert_json5("connect/endpoints", f'["tcp/127.0.0.1:{port}"]')
    conf.insert_json5("scouting/multicast/enabled", "false")
    while True:
        try:
            return zenoh.open(conf)
        except Exception:
            assert time.monotonic() < deadline, "the run's router never came up"
            time.sleep(0.1)


class Listener:
    """Every liveliness token and every data sample of a domain, as they come."""

    def __init__(self, session, domain: int):
        self.lock = threading.Lock()
        self.tokens: Dict[str, str] = {}
        self.samples: List[Tuple[str, bytes, bytes]] = []
        self.sub = session.declare_subscriber(f"{domain}/**", self.on_sample)
        self.lv = session.liveliness().declare_subscriber(f"@ros2_lv/{domain}/**", self.on_token, history=True)

    def on_sample(self, s) -> None:
        att = s.attachment.to_bytes() if s.attachment is not None else b""
        with self.lock:
            self.samples.append((str(s.key_expr), s.payload.to_bytes(), att))

    def on_token(self, s) -> None:
        with self.lock:
            self.tokens.setdefault(str(s.key_expr), str(s.kind))


def read_csv(path: pathlib.Path):
    with open(path, newline="") as f:
        rows = list(csv.reader(f))
    return rows[0], rows[1:]


def run_with_client(cli, tmp_path, extra: List[str], domain: int):
    port = free_port()
    out = tmp_path / "out"
    args = [str(cli), "net", str(ROBOTS), "--out", str(out), "--no-plots", "--quiet", "--ros2",
            "--listen", f"tcp/127.0.0.1:{port}",
            "--set", f"t_end={T_END}", "--set", f"network.time_scale={TIME_SCALE}", *extra]
    proc = subprocess.Popen(args, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    try:
        session = client(port, time.monotonic() + 60)
        listener = Listener(session, domain)
        _, err = proc.communicate(timeout=180)
        time.sleep(0.5)
        with listener.lock:
            tokens, samples = dict(listener.tokens), list(listener.samples)
        session.close()
    finally:
        if proc.poll() is None:
            proc.kill()
    assert proc.returncode == 0, err
    return out, tokens, samples


def test_a_zenoh_client_sees_the_topics_and_decodes_the_run(cli, tmp_path):
    out, tokens, samples = run_with_client(cli, tmp_path, [], 0)
    ts = typestore()

    # `ros2 topic list -t` from the tokens: the topics, their types and their nodes.
    parsed = [parse_token(k) for k in tokens]
    nodes = {t["node"] for t in parsed if t["kind"] == "NN"}
    assert nodes == {"auxlayer_physical", "auxlayer_auxiliary"}
    pubs = [t for t in parsed if t["kind"] == "MP"]
    listed = {(t["topic"], t["type"]) for t in pubs}
    assert listed == {(topic, ty) for topic, (ty, _) in PUBLISHED.items()}
    for t in parsed:
        assert (t["domain"], t["enclave"], t["namespace"]) == (0, "/", "/"), t
    for t in pubs:
        ty, node = PUBLISHED[t["topic"]]
        assert node in (None, t["node"]), t
        # The type hash is the one rosbags computes (REP-2016), and the QoS is ROS 2's
        # default (reliable, volatile, keep last 10) in rmw_zenoh's compact form.
        assert t["hash"] == ts.hash_rihs01(ty), t
        assert t["qos"] == ":2:,10:,:,:,,", t
    # Both layer nodes publish events; everything else has one publisher.
    assert sorted(t["node"] for t in pubs if t["topic"] == "/auxlayer/events") == ["auxlayer_auxiliary", "auxlayer_physical"]

    # Data: every key is a listed topic's, with its type and hash.
    keys = {f"0/{t['topic'][1:]}/{t['type'].replace('/msg/', '::msg::dds_::')}_/{t['hash']}": t for t in pubs}
    by_pub: Dict[bytes, List[Tuple[str, int, int, bytes]]] = {}
    for key, payload, att in samples:
        assert key in keys, key
        assert len(att) == 33 and att[16] == 16, (key, att)
        seq, stamp = struct.unpack_from("<qq", att, 0)
        by_pub.setdefault(att[17:], []).append((key, seq, stamp, payload))
    # One GID per publisher (events: two), each always on the same key, numbered one
    # more per message.
    assert len(by_pub) == len(pubs) == len(PUBLISHED) + 1
    for gid, msgs in by_pub.items():
        assert len({k for k, *_ in msgs}) == 1, gid
        seqs = [s for _, s, _, _ in msgs]
        assert seqs == list(range(seqs[0], seqs[0] + len(seqs))), (msgs[0][0], seqs[:5])

    # Payloads decode with rosbags to the run's own rows and events.
    header, rows = read_csv(out / "trajectory.csv")
    times = [float(r[0]) for r in rows]
    col = {name: j for j, name in enumerate(header)}
    _, ev_rows = read_csv(out / "events.csv")
    logged = {(float(t), layer, int(agent) if agent else 0, int(seq)) for t, layer, agent, seq in ev_rows}
    events = [(stamp, ts.deserialize_cdr(p, "auxlayer_msgs/msg/Event"))
              for msgs in by_pub.values() for k, _, stamp, p in msgs if keys[k]["topic"] == "/auxlayer/events"]
    assert events
    for _, e in events:
        assert (e.t, e.layer, e.agent, e.sequence) in logged, e
    # The source timestamp is the run's wall clock: start + t / time_scale.
    starts = [stamp - round(e.t / TIME_SCALE * 1e9) for stamp, e in events]
    assert max(starts) - min(starts) <= 1
    start = min(starts)
    names = {"/auxlayer/physical/state": [f"x{i}" for i in (1, 2, 3)],
             "/auxlayer/auxiliary/state": [f"z{i}" for i in (1, 2, 3)],
             "/auxlayer/attack": ["d_norm"]}
    matched = 0
    for gid, msgs in by_pub.items():
        topic = keys[msgs[0][0]]["topic"]
        if topic == "/auxlayer/events":
            continue
        ty = PUBLISHED[topic][0]
        first_t = None
        for k, seq, stamp, payload in msgs:
            t = (stamp - start) * TIME_SCALE / 1e9
            j = min(range(len(times)), key=lambda j: abs(times[j] - t))
            assert abs(times[j] - t) <= 2 * TIME_SCALE * 1e-9, (topic, t)
            if first_t is None:
                first_t = times[j]
                # Numbered from 1 at the run's first row: the messages before the
                # client joined are counted too.
                assert seq == j + 1, (topic, seq, j)
            m = ts.deserialize_cdr(payload, ty)
            row = rows[j]
            if topic.startswith("/robot"):
                i = topic[len("/robot")]
                assert (m.x, m.y) == (float(row[col[f"px{i}"]]), float(row[col[f"py{i}"]]))
                x = float(row[col[f"x{i}"]])
                assert abs(m.theta - (x + math.pi / 2) % (2 * math.pi)) < 1e-12
            elif topic in names:
                assert list(m.data) == [float(row[col[n]]) for n in names[topic]], (topic, t)
            matched += 1
        # From its first message on, a topic missed no row.
        assert len(msgs) == sum(1 for t in times if t >= first_t - 1e-9), topic
    assert matched >= 10 * len(PUBLISHED)


def test_humble_a_domain_and_a_namespace_change_keys_and_tokens(cli, tmp_path):
    ros2 = 'network.ros2={domain=7, namespace="/lab", distro="humble"}'
    _, tokens, samples = run_with_client(cli, tmp_path, ["--set", ros2, "--set", "t_end=6"], 7)
    parsed = [parse_token(k) for k in tokens]
    assert {t["namespace"] for t in parsed} == {"/lab"}
    pubs = [t for t in parsed if t["kind"] == "MP"]
    assert {t["topic"] for t in pubs} == {"/lab" + topic for topic in PUBLISHED}
    assert {t["hash"] for t in pubs} == {"TypeHashNotSupported"}
    assert samples
    for key, _, _ in samples:
        assert key.startswith("7/lab/") and key.endswith("_/TypeHashNotSupported"), key


# --- External robots: stand-ins in Python close the loop -----------------------------

LAB = SCENARIOS / "lab-khepera.toml"
STANDIN = pathlib.Path(__file__).resolve().parents[1] / "examples" / "ros2_robots.py"
LOOP_T_END = 20.0
LOOP_SCALE = 2.0
STANDIN_RATE = 100.0
CONTROLLER_RATE = 50.0  # lab-khepera.toml's [hardware] controller_rate


def wait_listening(port: int, proc: subprocess.Popen) -> None:
    """Until something accepts TCP connections on the port (or the process ended)."""
    deadline = time.monotonic() + 60
    while proc.poll() is None and time.monotonic() < deadline:
        try:
            with socket.create_connection(("127.0.0.1", port), timeout=1):
                return
        except OSError:
            time.sleep(0.05)


def run_loop(cli, tmp_path, standin: List[str], t_end: float = LOOP_T_END, node: List[str] = ()):
    """The physical node with external robots, the auxiliary node and the stand-ins, each
    a process of its own; their exit codes and standard errors, and the stand-ins'
    report."""
    key = tmp_path / "key"
    key.write_text(subprocess.run([str(cli), "keygen"], capture_output=True, text=True, check=True).stdout)
    port = free_port()
    endpoint = f"tcp/127.0.0.1:{port}"
    sets = ["--set", f"t_end={t_end}", "--set", f"network.time_scale={LOOP_SCALE}",
            "--set", 'network.attack="local"']
    logs = tmp_path / "nodes"
    common = ["--key", str(key), "--log", str(logs), *sets]
    procs = {
        "physical": subprocess.Popen(
            [str(cli), "node", "physical", str(LAB), "--ros2", "--robots", "external", "--listen", endpoint, *common, *node],
            stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True),
    }
    # The others connect once the physical node (the router) listens.
    wait_listening(port, procs["physical"])
    procs.update({
        "robots": subprocess.Popen(
            [sys.executable, str(STANDIN), str(LAB), "--connect", endpoint, "--time-scale", str(LOOP_SCALE),
             "--rate", str(STANDIN_RATE), "--out", str(tmp_path / "robots.json"), "--duration", str(t_end / LOOP_SCALE + 20),
             *standin],
            stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True),
        "auxiliary": subprocess.Popen(
            [str(cli), "node", "auxiliary", str(LAB), "--connect", endpoint, *common],
            stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True),
    })
    out = {}
    try:
        for name, p in procs.items():
            _, err = p.communicate(timeout=t_end / LOOP_SCALE + 90)
            out[name] = (p.returncode, err)
    finally:
        for p in procs.values():
            if p.poll() is None:
                p.kill()
    report = json.loads((tmp_path / "robots.json").read_text()) if (tmp_path / "robots.json").exists() else None
    return out, report, logs


def test_standins_close_the_loop_like_the_simulated_robots(cli, tmp_path):
    out, report, logs = run_loop(cli, tmp_path, [])
    for name, (rc, err) in out.items():
        assert rc == 0, f"{name}: {err}"
    phys_err = out["physical"][1]
    assert "robots: robot 1:" in phys_err and "0 not finite" in phys_err, phys_err
    counts = json.loads((logs / "physical" / "robots.json").read_text())
    assert counts["unknown_robot"] == 0 and counts["not_finite"] == [0, 0, 0], counts
    ticks = int(LOOP_T_END * CONTROLLER_RATE) + 1
    # One command per controller tick, and the stand-ins got nearly all of them.
    assert counts["commands"] == [ticks] * 3, counts
    for r in report["robots"]:
        assert r["commands"] >= 0.95 * ticks, r

    # The final poses: the robots' own reports as the node applied them at its last
    # tick (the last row of its log).
    header, rows = read_csv(logs / "physical" / "samples.csv")
    assert float(rows[-1][0]) == LOOP_T_END
    final = {i: (float(rows[-1][header.index(f"px{i}")]), float(rows[-1][header.index(f"py{i}")])) for i in (1, 2, 3)}
    # Every position the node logged is one a stand-in reported, to the bit: the node
    # runs on the robots' reports, not on its own integration.
    for r in report["robots"]:
        i = r["robot"]
        sent = {tuple(p) for p in r["published"]}
        logged = [(float(row[header.index(f"px{i}")]), float(row[header.index(f"py{i}")])) for row in rows]
        assert all(p in sent for p in logged), (i, [p for p in logged if p not in sent][:3])

    # The prediction, as `net` makes it: the simulator with the nodes' tick semantics
    # (the rules checked at the controller's ticks) and the layers' median latency as
    # the delay of their messages (`net`'s summary, "prediction").
    latency = sorted(
        l for node in ("physical", "auxiliary")
        for l in json.loads((logs / node / "stats.json").read_text())["latency_us"])
    median = latency[len(latency) // 2] * 1e-6 * LOOP_SCALE

    def predicted(delay: float) -> Dict[int, Tuple[float, float]]:
        sim = tmp_path / f"sim-{delay:.6f}"
        subprocess.run([str(cli), "run", str(LAB), "--out", str(sim), "--no-plots", "--set", f"t_end={LOOP_T_END}",
                        "--set", 'hardware.events="ticks"', "--set", f"hardware.delay={delay!r}"],
                       check=True, capture_output=True)
        h, r = read_csv(sim / "trajectory.csv")
        return {i: (float(r[-1][h.index(f"px{i}")]), float(r[-1][h.index(f"py{i}")])) for i in (1, 2, 3)}

    # The robot loop adds a delay the prediction does not have: a pose is up to one
    # report interval old when it leaves a stand-in, then travels to the node, and the
    # command travels back (its latency measured by the stand-ins from the attachment's
    # source time; the pose's taken to be the same: one machine, one router). What that
    # explains: how far the predicted final poses move when the delay in the loop is
    # anything from 0 to it (the simulator puts it on the layers' messages).
    lat = sorted(l for r in report["robots"] for l in r["latency_ns"])
    p99 = lat[int(0.99 * (len(lat) - 1))] * 1e-9
    # A physical tick that started late sent its commands late by as much (the node's
    # own measure of its lateness, in wall time): on a busy machine part of the loop.
    late = json.loads((logs / "physical" / "stats.json").read_text())["lateness"]["max_us"] * 1e-6
    loop_delay = (1.0 / STANDIN_RATE + 2 * p99 + late) * LOOP_SCALE
    want = predicted(median)
    spread = [predicted(loop_delay * k / 16) for k in range(17)]
    for i in (1, 2, 3):
        tol = max(math.dist(want[i], p[i]) for p in spread)
        err = math.dist(want[i], final[i])
        print(f"robot {i}: stand-in ({final[i][0]:.5f}, {final[i][1]:.5f}), predicted ({want[i][0]:.5f}, {want[i][1]:.5f}), "
              f"|diff| {err * 1e3:.2f} mm, explained by a loop delay up to {loop_delay * 1e3:.1f} ms of run time: {tol * 1e3:.2f} mm")
        assert err <= tol, (i, err, tol)


@pytest.mark.parametrize("fault,robot,why", [
    (["--stop", "2@3"], 2, "no pose report for"),
    (["--nan", "1@3"], 1, "of its reports refused as not finite"),
    (["--wrong-id", "3=4@3"], 3, "reports refused from robots the scenario does not have"),
])
def test_a_faulty_standin_ends_the_run_naming_the_robot(cli, tmp_path, fault, robot, why):
    out, _, logs = run_loop(cli, tmp_path, fault, t_end=10.0)
    rc, err = out["physical"]
    assert rc != 0, err
    assert f"robot {robot} (/robot{robot}/pose): no pose report" in err, err
    assert why in err, err
    counts = json.loads((logs / "physical" / "robots.json").read_text())
    if fault[0] == "--nan":
        assert counts["not_finite"][robot - 1] > 0, counts
    if fault[0] == "--wrong-id":
        assert counts["unknown_robot"] > 0, counts


def test_odometry_reports_drive_the_node_too(cli, tmp_path):
    """`network.ros2.pose = "odometry"`: nav_msgs/msg/Odometry on /robot<i>/odom, the
    heading from the orientation quaternion."""
    out, report, logs = run_loop(cli, tmp_path, ["--odometry"], t_end=6.0,
                                 node=["--set", 'network.ros2.pose="odometry"'])
    for name, (rc, err) in out.items():
        assert rc == 0, f"{name}: {err}"
    counts = json.loads((logs / "physical" / "robots.json").read_text())
    assert all(a > 0 for a in counts["applied"]) and counts["not_finite"] == [0, 0, 0], counts
    header, rows = read_csv(logs / "physical" / "samples.csv")
    for r in report["robots"]:
        i = r["robot"]
        sent = {tuple(p) for p in r["published"]}
        logged = [(float(row[header.index(f"px{i}")]), float(row[header.index(f"py{i}")])) for row in rows]
        assert all(p in sent for p in logged), i
