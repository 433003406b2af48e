"""The trajectory and the events as NumPy arrays and DataFrames: shapes and names."""

from __future__ import annotations

import numpy as np

import auxlayer
from conftest import PAPER, SCENARIOS


def test_paper_scenario_arrays_and_columns():
    res = auxlayer.Scenario.from_file(PAPER).run()
    n = 5
    cols = ["t"] + [f"x{i}" for i in range(1, n + 1)] + [f"z{i}" for i in range(1, n + 1)] + ["eta", "nu", "d_norm"]
    assert res.columns == cols
    tr = res.trajectory
    assert list(tr.columns) == cols
    rows = len(tr)
    assert rows > 2000  # every 0.01 s over 20 s, plus a row per event
    a = res.arrays()
    assert a["t"].shape == (rows,)
    assert a["x"].shape == (rows, n) and a["z"].shape == (rows, n)
    for k in ("eta", "nu", "d_norm"):
        assert a[k].shape == (rows,)
    assert a["x"].dtype == np.float64
    np.testing.assert_array_equal(a["x"], tr[[f"x{i}" for i in range(1, n + 1)]].to_numpy())
    np.testing.assert_array_equal(a["nu"], tr["nu"].to_numpy())
    assert a["t"][0] == 0.0 and a["t"][-1] == 20.0
    assert np.all(np.diff(a["t"]) > 0)
    # Views of one matrix, not copies.
    assert np.shares_memory(a["x"], res.matrix())
    assert res.matrix().shape == (rows, len(cols))
    np.testing.assert_array_equal(a["x"][-1], res.summary["final"]["x"])


def test_events_dataframe():
    res = auxlayer.Scenario.from_file(PAPER).run()
    ev = res.events
    assert list(ev.columns) == ["t", "layer", "agent"]
    assert ev["t"].dtype == np.float64 and str(ev["agent"].dtype) == "Int64"
    # The paper's rule is layer-wide: no agent (as events.csv leaves the field empty).
    assert ev["agent"].isna().all()
    counts = ev["layer"].value_counts()
    assert counts["physical"] == res.summary["events"]["physical"]["count"]
    assert counts["auxiliary"] == res.summary["events"]["auxiliary"]["count"]
    assert np.all(np.diff(ev["t"].to_numpy()) >= 0)
    np.testing.assert_array_equal(res.arrays()["event_t"], ev["t"].to_numpy())
    per_layer = ev[ev["layer"] == "physical"]["t"].to_numpy()
    assert np.isclose(np.diff(np.concatenate([[0.0], per_layer])).min(), res.summary["events"]["physical"]["min_interval"])


def test_per_agent_events_name_their_agent():
    res = auxlayer.Scenario.from_file(PAPER, ['trigger.kind="distributed"', "t_end=2.0"]).run()
    agents = res.events["agent"]
    assert str(agents.dtype) == "Int64" and not agents.isna().any()
    assert set(agents.astype(int)) <= set(range(1, 6)) and len(set(agents.astype(int))) > 1


def test_robot_scenario_has_positions():
    res = auxlayer.Scenario.from_file(SCENARIOS / "paper-robots-attack.toml").run()
    n = res.scenario.agents
    extra = [c for i in range(1, n + 1) for c in (f"px{i}", f"py{i}")]
    assert res.columns[3 + 2 * n : -1] == extra
    a = res.arrays()
    rows = len(res.trajectory)
    assert a["px"].shape == (rows, n) and a["py"].shape == (rows, n)
    np.testing.assert_array_equal(a["py"][:, 0], res.trajectory["py1"].to_numpy())
    radii = np.asarray(res.summary["robots"]["radii"])
    np.testing.assert_allclose(np.hypot(a["px"], a["py"])[0], radii, rtol=1e-9)


def test_continuous_coupling_has_no_events():
    res = auxlayer.Scenario.from_file(PAPER, {"trigger": {"kind": "continuous"}, "t_end": 2.0}).run()
    assert len(res.events) == 0
    assert list(res.events.columns) == ["t", "layer", "agent"]
    assert res.arrays()["event_t"].shape == (0,)
