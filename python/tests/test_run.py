"""A run from Python gives the command line's results for the same scenario."""

from __future__ import annotations

import csv
import json
import pickle
import sys

import numpy as np
import pandas as pd
import pytest

import auxlayer
from conftest import PAPER, SCENARIOS, run_cli, sets, without_times

def grid_decimals(overrides):
    """The decimals of an Euler run's step (its times are written as ``k * dt`` with
    them), or None."""
    from decimal import Decimal

    if 'solver.method="euler"' not in overrides:
        return None
    dt = next(o.split("=", 1)[1] for o in overrides if o.startswith("solver.dt="))
    return -Decimal(repr(float(dt))).as_tuple().exponent


def read_csv(path):
    """Header and rows as text (float() of the text is exact, whatever the pandas)."""
    with open(path, newline="") as f:
        rows = list(csv.reader(f))
    return rows[0], rows[1:]


CASES = [
    (PAPER, []),
    (PAPER, ["auxiliary.beta=2.5", 'trigger.norm="spectral"']),
    (PAPER, ['solver.method="euler"', "solver.dt=1e-4", "t_end=5.0"]),
    (SCENARIOS / "paper" / "beta5.toml", ['solver.method="adaptive"']),
    (SCENARIOS / "paper-robots-attack.toml", []),
]


@pytest.mark.parametrize("path,overrides", CASES, ids=lambda c: str(c))
def test_results_equal_the_cli_summary_trajectory_and_events(cli, tmp_path, path, overrides):
    out = tmp_path / "run"
    p = run_cli(cli, "run", str(path), "--out", str(out), "--no-plots", "--json", *sets(overrides))
    assert p.returncode == 0, p.stderr
    res = auxlayer.Scenario.from_file(path, overrides).run()
    assert without_times(res.summary) == without_times(json.loads((out / "summary.json").read_text()))
    assert without_times(res.summary) == without_times(json.loads(p.stdout))

    # trajectory.csv is written with shortest round-trip floats: equal to the bit.
    # Euler times are written as k * dt with the decimals of dt, the rest to the bit.
    grid = grid_decimals(overrides)
    on_grid = (lambda t: np.round(t, grid)) if grid is not None else (lambda t: t)
    header, rows = read_csv(out / "trajectory.csv")
    assert header == res.columns == list(res.trajectory.columns)
    written = np.array(rows, dtype=float)
    np.testing.assert_array_equal(written[:, 1:], res.trajectory.to_numpy()[:, 1:])
    np.testing.assert_array_equal(written[:, 0], on_grid(res.trajectory["t"].to_numpy()))
    if grid is not None:
        assert max(len(r[0].partition(".")[2]) for r in rows) <= grid

    header, rows = read_csv(out / "events.csv")
    assert header == ["t", "layer", "agent"]
    np.testing.assert_array_equal([float(r[0]) for r in rows], on_grid(res.events["t"].to_numpy()))
    assert [r[1] for r in rows] == list(res.events["layer"])
    # events.csv leaves the agent empty for a layer-wide sample; the DataFrame has <NA>.
    assert [int(r[2]) if r[2] else None for r in rows] == [
        None if pd.isna(a) else int(a) for a in res.events["agent"]
    ]
    assert str(res.events["agent"].dtype) == "Int64"


def test_with_overrides_equals_the_same_keys_given_at_load():
    base = auxlayer.Scenario.from_file(PAPER)
    a = base.with_overrides({"auxiliary.beta": 2.5, "trigger.norm": "spectral"})
    b = auxlayer.Scenario.from_file(PAPER, ["auxiliary.beta=2.5", 'trigger.norm="spectral"'])
    assert a.overrides == b.overrides == ["auxiliary.beta=2.5", 'trigger.norm="spectral"']
    assert base.overrides == []
    assert without_times(a.run().summary) == without_times(b.run().summary)
    assert a.run().summary["beta"] == 2.5


def test_numpy_values_and_tables_as_overrides():
    sc = auxlayer.Scenario.from_file(PAPER).with_overrides(
        {
            "auxiliary.beta": np.float64(0.5),
            "physical.initial": np.array([1.0, 2.0, 3.0, 4.0, 5.5]),
            "solver.max_events": np.int64(100000),
        }
    )
    res = sc.run()
    assert res.summary["beta"] == 0.5
    assert res.arrays()["x"][0].tolist() == [1.0, 2.0, 3.0, 4.0, 5.5]
    cont = sc.with_overrides({"trigger": {"kind": "continuous"}})
    assert cont.run().summary["trigger"] == "continuous"


def test_to_toml_from_toml_and_pickle_give_the_same_scenario():
    sc = auxlayer.Scenario.from_file(PAPER, {"auxiliary.beta": 2.5, "t_end": 5.0})
    again = auxlayer.Scenario.from_toml(sc.to_toml())
    assert again.name == sc.name == "paper-simulation"
    unpickled = pickle.loads(pickle.dumps(sc))
    want = without_times(sc.run().summary)
    assert without_times(again.run().summary) == want
    assert without_times(unpickled.run().summary) == want


def test_from_dict_builds_the_file_scenario():
    d = {
        "name": "paper-simulation",
        "t_end": 20.0,
        "physical": {
            "edges": [[1, 2], [1, 3], [1, 5], [2, 3], [3, 4]],
            "pinned": [1],
            "leader": 7.33861,
            "initial": np.array([1.0, 2.0, 3.0, 4.0, 5.0]),
        },
        "auxiliary": {"beta": 1.0, "design": "mirror", "initial": [0.0] * 5},
        "attack": {"kind": "offset", "target": -5.0},
        "trigger": {
            "kind": "dynamic", "c1": 0.04, "c2": 0.04, "c3": 0.1,
            "sigma1": 1.0, "sigma2": 1.0, "omega": 1.0, "mu": 0.27775,
        },
        "solver": {"method": "adaptive", "rtol": 1e-10, "atol": 1e-12},
    }
    a = auxlayer.Scenario.from_dict(d).run().summary
    b = auxlayer.Scenario.from_file(PAPER).run().summary
    assert without_times(a) == without_times(b)


def test_a_run_stopped_by_a_guard_returns_its_termination(cli, tmp_path):
    ov = {"solver.max_events": 10}
    res = auxlayer.Scenario.from_file(PAPER, ov).run()
    assert not res.completed
    assert res.termination["kind"] == "too-many-events"
    p = run_cli(cli, "run", str(PAPER), "--out", str(tmp_path), "--no-plots", "--json", "--set", "solver.max_events=10")
    assert p.returncode == 3
    assert without_times(res.summary) == without_times(json.loads(p.stdout))
    with pytest.raises(auxlayer.GuardError) as e:
        auxlayer.Scenario.from_file(PAPER, ov).run(raise_on_guard=True)
    assert f"error: {e.value}" == p.stderr.strip().splitlines()[-1]
    assert e.value.result.termination == res.termination


def test_check_equals_cli_check_json(cli):
    ov = ["auxiliary.beta=2.5", 'trigger.norm="spectral"']
    p = run_cli(cli, "check", str(PAPER), "--json", *sets(ov))
    assert p.returncode == 0, p.stderr
    want = json.loads(p.stdout)
    assert auxlayer.check(auxlayer.Scenario.from_file(PAPER, ov)) == want
    assert auxlayer.check(PAPER, ov) == want
    assert all(c["holds"] for c in want["conditions"])


def test_solve_time_is_reported():
    res = auxlayer.Scenario.from_file(PAPER).run()
    assert 0.0 < res.solve_s < 10.0


def test_plot_without_matplotlib_says_how_to_install_it(monkeypatch):
    res = auxlayer.Scenario.from_file(PAPER, {"t_end": 1.0}).run()
    monkeypatch.setitem(sys.modules, "matplotlib", None)
    monkeypatch.setitem(sys.modules, "matplotlib.pyplot", None)
    with pytest.raises(ModuleNotFoundError) as e:
        res.plot()
    assert 'pip install "./python[plot]"' in str(e.value)
