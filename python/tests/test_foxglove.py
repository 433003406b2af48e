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
import struct
import subprocess
import threading
import time
from typing import Dict, List, Tuple

import pytest

from conftest import SCENARIOS

ws_client = pytest.importorskip("websockets.sync.client")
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


def test_a_live_client_receives_every_channel_consistent_with_the_run(cli, tmp_path):
    out = tmp_path / "out"
    mcap_path = tmp_path / "run.mcap"
    proc = subprocess.Popen(
        [
            str(cli), "net", str(ROBOTS), "--out", str(out), "--no-plots", "--quiet",
            "--mcap", str(mcap_path), "--foxglove", "127.0.0.1:0",
            "--set", f"t_end={T_END}", "--set", f"network.time_scale={TIME_SCALE}",
        ],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    err: "queue.Queue[str]" = queue.Queue()
    threading.Thread(target=lines_of, args=(proc.stderr, err), daemon=True).start()
    stderr: List[str] = []
    url = None
    t0 = time.monotonic()
    while url is None:
        assert time.monotonic() - t0 < 60, "no server address: " + "".join(stderr)
        try:
            line = err.get(timeout=1)
        except queue.Empty:
            assert proc.poll() is None, "net ended: " + "".join(stderr)
            continue
        stderr.append(line)
        m = re.match(r"foxglove: serving (ws://\S+)", line)
        if m:
            url = m.group(1)

    channels: Dict[int, dict] = {}
    received: Dict[str, List[Tuple[int, bytes]]] = {}
    with ws_client.connect(url, subprotocols=["foxglove.sdk.v1"], open_timeout=20, max_size=None) as ws:
        assert ws.subprotocol == "foxglove.sdk.v1"
        info = json.loads(ws.recv(timeout=20))
        assert info["op"] == "serverInfo", info
        # The channels are advertised at once, before the nodes send anything.
        while True:
            m = ws.recv(timeout=20)
            assert isinstance(m, str), "a message before the advertisement"
            m = json.loads(m)
            if m["op"] == "advertise":
                channels.update({c["id"]: c for c in m["channels"]})
                break
        subs = [{"id": i, "channelId": cid} for i, cid in enumerate(sorted(channels))]
        by_sub = {s["id"]: channels[s["channelId"]] for s in subs}
        ws.send(json.dumps({"op": "subscribe", "subscriptions": subs}))
        # Until the run ends (the server then closes the connection).
        while True:
            try:
                m = ws.recv(timeout=60)
            except Exception:  # closed at the end of the run
                break
            if isinstance(m, str):
                continue
            assert m[0] == 1, f"opcode {m[0]}"
            if not received:
                # Live: the first message comes before the run's outputs are written.
                assert not (out / "trajectory.csv").exists()
            sub, log_time = struct.unpack_from("<IQ", m, 1)
            received.setdefault(by_sub[sub]["topic"], []).append((log_time, bytes(m[13:])))
    rest, _ = proc.communicate(timeout=120)
    while not err.empty():
        stderr.append(err.get())
    assert proc.returncode == 0, "".join(stderr)
    served = [l for l in stderr if l.startswith("foxglove: ") and "served" in l]
    assert served and served[0].rstrip().endswith(", 0 feed messages dropped"), served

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
    # And byte for byte the messages of the run's recording at the same log times.
    rec = recorded(mcap_path)
    for topic, msgs in received.items():
        for log, data in msgs:
            assert data in rec.get((topic, log), []), (topic, log)
