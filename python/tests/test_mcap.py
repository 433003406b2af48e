"""MCAP recordings (`auxlayer run --mcap`, `Result.to_mcap`) decoded with the `mcap` and
`mcap-ros2-support` packages, and the CDR encoders pinned against `rosbags`."""

from __future__ import annotations

import csv
import pathlib
from typing import Dict, List, Tuple

import pytest

from auxlayer import Scenario

from conftest import SCENARIOS, run_cli

mcap_reader = pytest.importorskip("mcap.reader")
mcap_ros2_decoder = pytest.importorskip("mcap_ros2.decoder")
rosbags_typesys = pytest.importorskip("rosbags.typesys")

ROBOTS = SCENARIOS / "paper-robots-attack.toml"

# The type hash of `auxlayer_msgs/msg/Event`, as the Rust crate pins it
# (crates/auxlayer-ros/tests/messages.rs).
EVENT_HASH = "RIHS01_bdf20d2833ce522dd0866688c616a9547ec083796ad9e5577f017bf19f958dad"
EVENT_MSG = "float64 t\nstring layer\nuint32 agent\nuint64 sequence\n"


def decoded(path: pathlib.Path) -> Tuple[Dict[str, list], Dict[str, dict]]:
    """Per topic: (log time, decoded message, raw CDR); and per topic its channel."""
    topics: Dict[str, list] = {}
    channels: Dict[str, dict] = {}
    with open(path, "rb") as f:
        reader = mcap_reader.make_reader(f, decoder_factories=[mcap_ros2_decoder.DecoderFactory()])
        assert reader.get_header().profile == "ros2"
        for schema, channel, message, msg in reader.iter_decoded_messages(log_time_order=False):
            assert schema.encoding == "ros2msg"
            assert channel.message_encoding == "cdr"
            channels[channel.topic] = {"schema": schema.name, "metadata": dict(channel.metadata)}
            topics.setdefault(channel.topic, []).append((message.log_time, msg, bytes(message.data)))
    return topics, channels


def read_csv(path: pathlib.Path) -> Tuple[List[str], List[List[str]]]:
    with open(path, newline="") as f:
        rows = list(csv.reader(f))
    return rows[0], rows[1:]


def ns(t: float) -> int:
    """Whole nanoseconds of `t` seconds, as the recording stamps them."""
    return int(round(t * 1e9))


def check_against_csv(mcap_path: pathlib.Path, out: pathlib.Path) -> None:
    topics, channels = decoded(mcap_path)
    header, rows = read_csv(out / "trajectory.csv")
    assert rows
    # Rebuild every row of trajectory.csv from the topics, named by the channels' metadata.
    row_topics = [
        "/auxlayer/physical/state",
        "/auxlayer/auxiliary/state",
        "/auxlayer/physical/internal",
        "/auxlayer/auxiliary/internal",
        "/auxlayer/extra",
        "/auxlayer/attack",
    ]
    rebuilt: Dict[str, List[float]] = {}
    times = None
    for topic in row_topics:
        assert channels[topic]["schema"] == "std_msgs/msg/Float64MultiArray"
        names = channels[topic]["metadata"]["columns"].split(",")
        msgs = topics[topic]
        assert len(msgs) == len(rows), topic
        if times is None:
            times = [m[0] for m in msgs]
        assert [m[0] for m in msgs] == times, topic
        for k, name in enumerate(names):
            rebuilt[name] = [m[1].data[k] for m in msgs]
    assert sorted(rebuilt) == sorted(header[1:])
    for j, name in enumerate(header):
        for k, row in enumerate(rows):
            want = float(row[j])
            if name == "t":
                assert times[k] == ns(want), f"row {k}: log time {times[k]} for t = {row[j]}"
            else:
                assert rebuilt[name][k] == want, f"row {k}, {name}: {rebuilt[name][k]!r} != {row[j]}"
    # Poses: x, y the positions, theta the heading x_i + pi/2 in [0, 2 pi).
    for i in (1, 2, 3):
        poses = topics[f"/robot{i}/pose"]
        assert channels[f"/robot{i}/pose"]["schema"] == "geometry_msgs/msg/Pose2D"
        assert [p[0] for p in poses] == times
        for k, (_, p, _) in enumerate(poses):
            assert p.x == rebuilt[f"px{i}"][k] and p.y == rebuilt[f"py{i}"][k]
            assert 0.0 <= p.theta < 2 * 3.141592653589793
            x = rebuilt[f"x{i}"][k]
            assert abs(p.theta - (x + 3.141592653589793 / 2) % (2 * 3.141592653589793)) < 1e-12
    # Events: every row of events.csv, in order, the time exact.
    _, events = read_csv(out / "events.csv")
    got = topics["/auxlayer/events"]
    assert channels["/auxlayer/events"]["schema"] == "auxlayer_msgs/msg/Event"
    assert len(got) == len(events) > 0
    seq: Dict[Tuple[str, int], int] = {}
    for (log, e, _), (t, layer, agent) in zip(got, events):
        assert e.t == float(t)
        assert log == ns(float(t))
        assert e.layer == layer
        assert e.agent == (int(agent) if agent else 0)
        seq[(layer, e.agent)] = seq.get((layer, e.agent), 0) + 1
        assert e.sequence == seq[(layer, e.agent)]


def test_cli_recording_reproduces_trajectory_and_events(cli, tmp_path):
    out = tmp_path / "out"
    path = tmp_path / "robots.mcap"
    r = run_cli(cli, "run", str(ROBOTS), "--out", str(out), "--no-plots", "--mcap", str(path))
    assert r.returncode == 0, r.stderr
    check_against_csv(path, out)


def test_scenario_key_writes_into_the_output_directory(cli, tmp_path):
    out = tmp_path / "out"
    r = run_cli(
        cli, "run", str(ROBOTS), "--out", str(out), "--no-plots", "--set", 'output.mcap="rec/run.mcap"'
    )
    assert r.returncode == 0, r.stderr
    check_against_csv(out / "rec" / "run.mcap", out)


def test_result_to_mcap_matches_the_command_line(cli, tmp_path):
    out = tmp_path / "out"
    r = run_cli(cli, "run", str(ROBOTS), "--out", str(out), "--no-plots", "--mcap", str(tmp_path / "cli.mcap"))
    assert r.returncode == 0, r.stderr
    res = Scenario.from_file(ROBOTS).run()
    res.to_mcap(tmp_path / "py.mcap")
    check_against_csv(tmp_path / "py.mcap", out)
    a, _ = decoded(tmp_path / "cli.mcap")
    b, _ = decoded(tmp_path / "py.mcap")
    assert {k: [(m[0], m[2]) for m in v] for k, v in a.items()} == {
        k: [(m[0], m[2]) for m in v] for k, v in b.items()
    }


def test_to_mcap_into_a_missing_place_raises_oserror(tmp_path):
    blocker = tmp_path / "file"
    blocker.write_text("")
    res = Scenario.from_file(ROBOTS, overrides={"t_end": 1.0}).run()
    with pytest.raises(OSError, match="file"):
        res.to_mcap(blocker / "run.mcap")


def typestore():
    ts = rosbags_typesys.get_typestore(rosbags_typesys.Stores.ROS2_JAZZY)
    ts.register(rosbags_typesys.get_types_from_msg(EVENT_MSG, "auxlayer_msgs/msg/Event"))
    return ts


def test_encoder_bytes_are_those_of_rosbags(cli, tmp_path):
    """Every message of a recording is byte for byte what rosbags serializes for the
    same values, and the type hashes are rosbags' (REP-2016)."""
    out = tmp_path / "out"
    path = tmp_path / "robots.mcap"
    r = run_cli(
        cli, "run", str(ROBOTS), "--out", str(out), "--no-plots", "--mcap", str(path), "--set", "t_end=5.0"
    )
    assert r.returncode == 0, r.stderr
    ts = typestore()
    F = ts.types["std_msgs/msg/Float64MultiArray"]
    L = ts.types["std_msgs/msg/MultiArrayLayout"]
    P = ts.types["geometry_msgs/msg/Pose2D"]
    E = ts.types["auxlayer_msgs/msg/Event"]
    import numpy as np

    topics, channels = decoded(path)
    checked = 0
    for topic, msgs in topics.items():
        kind = channels[topic]["schema"]
        for _, m, raw in msgs:
            if kind == "std_msgs/msg/Float64MultiArray":
                v = F(layout=L(dim=[], data_offset=0), data=np.array(m.data, dtype=np.float64))
            elif kind == "geometry_msgs/msg/Pose2D":
                v = P(x=m.x, y=m.y, theta=m.theta)
            else:
                v = E(t=m.t, layer=m.layer, agent=m.agent, sequence=m.sequence)
            assert bytes(ts.serialize_cdr(v, kind)) == raw, topic
            checked += 1
    assert checked > 1000
    for kind, n in [("std_msgs/msg/Float64MultiArray", 3), ("geometry_msgs/msg/Pose2D", None)]:
        raw = topics["/auxlayer/physical/state" if n else "/robot1/pose"][0][2]
        assert len(raw) == (20 + 8 * n if n else 28)
    assert ts.hash_rihs01("auxlayer_msgs/msg/Event") == EVENT_HASH
    assert ts.hash_rihs01("geometry_msgs/msg/Twist") == (
        "RIHS01_9c45bf16fe0983d80e3cfe750d6835843d265a9a6c46bd2e609fcddde6fb8d2a"
    )


def test_twist_bytes_are_those_of_rosbags():
    """The Twist of a unicycle command (v = 0.25, w = -0.5), as the Rust crate pins it
    (crates/auxlayer-ros/tests/messages.rs, `TWIST_BYTES`)."""
    ts = typestore()
    T = ts.types["geometry_msgs/msg/Twist"]
    V = ts.types["geometry_msgs/msg/Vector3"]
    v = T(linear=V(x=0.25, y=0.0, z=0.0), angular=V(x=0.0, y=0.0, z=-0.5))
    raw = bytes(ts.serialize_cdr(v, "geometry_msgs/msg/Twist"))
    assert len(raw) == 52
    assert raw.hex() == TWIST_BYTES


TWIST_BYTES = (
    "00010000"
    "000000000000d03f" + "0000000000000000" * 2 + "0000000000000000" * 2 + "000000000000e0bf"
)
