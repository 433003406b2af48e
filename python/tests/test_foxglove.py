"""`auxlayer net --foxglove`: a client speaking the Foxglove WebSocket protocol (with
`websockets`) joins a networked run of the robot scenario while it runs, subscribes to
every advertised channel, decodes what arrives with `rosbags` against the advertised
`ros2msg` schemas, and checks it against the run's own `trajectory.csv`, `events.csv`
and MCAP recording."""

from __future__ import annotations

import csv
import json
import math
import pathlib
import queue
import re
import socket
import struct
import subprocess
import threading
import time
from typing import Dict, List, Tuple

import pytest

from conftest import SCENARIOS

ws_client = pytest.importorskip("websockets.sync.client")
ws_exceptions = pytest.importorskip("websockets.exceptions")
rosbags_typesys = pytest.importorskip("rosbags.typesys")
mcap_reader = pytest.importorskip("mcap.reader")

ROBOTS = SCENARIOS / "paper-robots-attack.toml"
# 10 s of run time at time scale 2: 5 s of wall time, long enough for a client to join
# after the server comes up on a busy machine, short enough for a test.
T_END = 10.0
TIME_SCALE = 2.0
SEPARATOR = "=" * 80


def register_schema(ts, name: str, text: str) -> None:
    """Registers a `ros2msg` schema (the type, then `MSG: pkg/Type` sections) in `ts`."""
    parts = text.split(SEPARATOR + "\n")
    types = rosbags_typesys.get_types_from_msg(parts[0], name)
    for part in parts[1:]:
        first, _, body = part.partition("\n")
        assert first.startswith("MSG: "), part
        sub = first[len("MSG: ") :].strip()
        if sub.count("/") == 1:
            pkg, typ = sub.split("/")
            sub = f"{pkg}/msg/{typ}"
        types.update(rosbags_typesys.get_types_from_msg(body, sub))
    ts.register(types)


def read_csv(path: pathlib.Path) -> Tuple[List[str], List[List[str]]]:
    with open(path, newline="") as f:
        rows = list(csv.reader(f))
    return rows[0], rows[1:]


def lines_of(stream, q: "queue.Queue[str]") -> None:
    for line in stream:
        q.put(line)


def recorded(path: pathlib.Path) -> Dict[Tuple[str, int], List[bytes]]:
    """The recording's messages by (topic, log time): several events can share one."""
    out: Dict[Tuple[str, int], List[bytes]] = {}
    with open(path, "rb") as f:
        for _, channel, message in mcap_reader.make_reader(f).iter_messages():
            out.setdefault((channel.topic, message.log_time), []).append(bytes(message.data))
    return out


class Command:
    """A command of the binary run in the background, its standard error read as it
    comes."""

    def __init__(self, args: List[str]):
        self.proc = subprocess.Popen(args, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
        self.err: "queue.Queue[str]" = queue.Queue()
        self.lines: List[str] = []
        self.reader = threading.Thread(target=lines_of, args=(self.proc.stderr, self.err), daemon=True)
        self.reader.start()

    def server_url(self) -> str:
        """The address the command's Foxglove server prints."""
        t0 = time.monotonic()
        while True:
            assert time.monotonic() - t0 < 60, "no server address: " + "".join(self.lines)
            try:
                line = self.err.get(timeout=1)
            except queue.Empty:
                assert self.proc.poll() is None, "the command ended: " + "".join(self.lines)
                continue
            self.lines.append(line)
            m = re.match(r"foxglove: serving (ws://\S+)", line)
            if m:
                return m.group(1)

    def finish(self, serves: bool = True) -> List[str]:
        """Waits for the command; its standard error. It must succeed, and its server
        (if it `serves`) must have dropped nothing."""
        self.proc.wait(timeout=120)
        self.reader.join(timeout=60)
        while not self.err.empty():
            self.lines.append(self.err.get())
        assert self.proc.returncode == 0, "".join(self.lines)
        if not serves:
            return self.lines
        served = [l for l in self.lines if l.startswith("foxglove: ") and "logged to the channels" in l]
        assert served and served[0].rstrip().endswith(", 0 feed messages dropped"), served
        return self.lines


def collect(url: str, out: pathlib.Path) -> Tuple[Dict[int, dict], Dict[str, List[Tuple[int, bytes]]]]:
    """Connects to the server, subscribes to every channel as soon as it is advertised,
    and takes every message until the server closes the connection (the end of the
    run): the channels by id, and per topic (log time, payload)."""
    channels: Dict[int, dict] = {}
    received: Dict[str, List[Tuple[int, bytes]]] = {}
    by_sub: Dict[int, dict] = {}
    with ws_client.connect(url, subprotocols=["foxglove.sdk.v1"], open_timeout=20, max_size=None) as ws:
        assert ws.subprotocol == "foxglove.sdk.v1"
        info = json.loads(ws.recv(timeout=20))
        assert info["op"] == "serverInfo", info
        while True:
            try:
                m = ws.recv(timeout=60)
            except ws_exceptions.ConnectionClosed:
                break
            if isinstance(m, str):
                m = json.loads(m)
                if m["op"] == "advertise":
                    new = [c for c in m["channels"] if c["id"] not in channels]
                    channels.update({c["id"]: c for c in new})
                    subs = [{"id": len(by_sub) + i, "channelId": c["id"]} for i, c in enumerate(new)]
                    by_sub.update({s["id"]: channels[s["channelId"]] for s in subs})
                    ws.send(json.dumps({"op": "subscribe", "subscriptions": subs}))
                continue
            assert m[0] == 1, f"opcode {m[0]}"
            if not received:
                # Live: the first message comes before the run's outputs are written.
                assert not (out / "trajectory.csv").exists()
            sub, log_time = struct.unpack_from("<IQ", m, 1)
            received.setdefault(by_sub[sub]["topic"], []).append((log_time, bytes(m[13:])))
    return channels, received


def net_args(cli, out: pathlib.Path, mcap_path: pathlib.Path) -> List[str]:
    return [
        str(cli), "net", str(ROBOTS), "--out", str(out), "--no-plots", "--quiet",
        "--mcap", str(mcap_path),
        "--set", f"t_end={T_END}", "--set", f"network.time_scale={TIME_SCALE}",
    ]


def test_net_serves_every_channel_live_consistent_with_the_run(cli, tmp_path):
    out = tmp_path / "out"
    mcap_path = tmp_path / "run.mcap"
    net = Command(net_args(cli, out, mcap_path) + ["--foxglove", "127.0.0.1:0"])
    channels, received = collect(net.server_url(), out)
    net.finish()
    check(out, mcap_path, channels, received)


def test_watch_serves_a_deployment_it_joins(cli, tmp_path):
    """`watch --foxglove` joins a `net` run on its router and serves what the layer
    nodes' feed carries: the same channels and messages as `net --foxglove` would."""
    out = tmp_path / "out"
    mcap_path = tmp_path / "run.mcap"
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    endpoint = f"tcp/127.0.0.1:{port}"
    net = Command(net_args(cli, out, mcap_path) + ["--listen", endpoint, "--run", "live"])
    t0 = time.monotonic()
    while True:
        try:
            socket.create_connection(("127.0.0.1", port), timeout=1).close()
            break
        except OSError:
            assert time.monotonic() - t0 < 60, "the router did not come up"
            assert net.proc.poll() is None, "net ended"
            time.sleep(0.05)
    # `watch` learns the channels from the first feed message, then starts its server
    # (with every channel there before a client connects).
    watch = Command([str(cli), "watch", "--connect", endpoint, "--run", "live", "--foxglove", "127.0.0.1:0"])
    channels, received = collect(watch.server_url(), out)
    watch.finish()
    net.finish(serves=False)
    check(out, mcap_path, channels, received)


def check(
    out: pathlib.Path,
    mcap_path: pathlib.Path,
    channels: Dict[int, dict],
    received: Dict[str, List[Tuple[int, bytes]]],
) -> None:
    """The channels are the recording's, every one got messages, and each message
    decodes (rosbags, the advertised schema) to values of the run's trajectory.csv and
    events.csv, byte for byte the recording's at the same log time; from its first
    message on, each channel missed nothing."""
    topics = {c["topic"]: c for c in channels.values()}
    want = {
        "/auxlayer/physical/state", "/auxlayer/auxiliary/state",
        "/auxlayer/physical/internal", "/auxlayer/auxiliary/internal",
        "/auxlayer/extra", "/auxlayer/attack", "/auxlayer/events",
        "/robot1/pose", "/robot2/pose", "/robot3/pose",
    }
    assert set(topics) == want
    for c in channels.values():
        assert (c["encoding"], c["schemaEncoding"]) == ("cdr", "ros2msg"), c
        # The arrays name their values as trajectory.csv does.
        assert ("columns" in c.get("metadata", {})) == (c["schemaName"] == "std_msgs/msg/Float64MultiArray"), c
    # A message on every channel, live.
    assert set(received) == want, sorted(received)

    # Decoded with rosbags against the advertised schemas.
    ts = rosbags_typesys.get_typestore(rosbags_typesys.Stores.EMPTY)
    for c in channels.values():
        if c["schemaName"] not in ts.types:
            register_schema(ts, c["schemaName"], c["schema"])
    decoded = {
        t: [(log, ts.deserialize_cdr(data, topics[t]["schemaName"])) for log, data in msgs]
        for t, msgs in received.items()
    }

    # Every event received live is in events.csv: its time, sender and sequence number.
    _, ev_rows = read_csv(out / "events.csv")
    logged = {(float(t), layer, int(agent) if agent else 0, int(seq)) for t, layer, agent, seq in ev_rows}
    events = decoded["/auxlayer/events"]
    for _, e in events:
        assert (e.t, e.layer, e.agent, e.sequence) in logged, e
    # The run's wall clock from the events (log time = start + t / time_scale, in ns).
    starts = [log - t_ns for log, e in events for t_ns in [round(e.t / TIME_SCALE * 1e9)]]
    assert max(starts) - min(starts) <= 1
    start = min(starts)

    # Every row received is a row of trajectory.csv, at its time, to the bit.
    header, rows = read_csv(out / "trajectory.csv")
    times = [float(r[0]) for r in rows]
    col = {name: j for j, name in enumerate(header)}
    matched = 0
    for topic in want - {"/auxlayer/events"}:
        for log, m in decoded[topic]:
            t = (log - start) * TIME_SCALE / 1e9
            k = min(range(len(times)), key=lambda k: abs(times[k] - t))
            assert abs(times[k] - t) <= 2 * TIME_SCALE * 1e-9, (topic, t, times[k])
            row = rows[k]
            if topic.startswith("/robot"):
                i = topic[len("/robot")]
                assert (m.x, m.y) == (float(row[col[f"px{i}"]]), float(row[col[f"py{i}"]]))
                x = float(row[col[f"x{i}"]])
                assert abs(m.theta - (x + math.pi / 2) % (2 * math.pi)) < 1e-12
            else:
                names = topics[topic]["metadata"]["columns"].split(",")
                assert list(m.data) == [float(row[col[n]]) for n in names], (topic, t)
            matched += 1
    assert matched >= 10 * len(want)

    print({t: len(v) for t, v in received.items()}, len(rows), "rows,", len(ev_rows), "events")
    # Nothing lost: from its first message on, a channel has every row and event of the
    # run (a client that joins late misses only the beginning).
    for topic in want - {"/auxlayer/events"}:
        first = (received[topic][0][0] - start) * TIME_SCALE / 1e9
        assert len(received[topic]) == sum(1 for t in times if t > first - 1e-6), topic
    for layer in ("physical", "auxiliary"):
        got = sorted((e.t, e.agent, e.sequence) for _, e in events if e.layer == layer)
        assert got, layer
        assert got == sorted(
            (t, agent, seq) for t, l, agent, seq in logged if l == layer and t >= got[0][0]
        ), layer
    # And byte for byte the messages of the run's recording at the same log times.
    rec = recorded(mcap_path)
    for topic, msgs in received.items():
        for log, data in msgs:
            assert data in rec.get((topic, log), []), (topic, log)
