"""Sweeps equal a loop of runs; the Dask path equals the rayon path."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

import auxlayer
from conftest import PAPER, timeless_columns


def loop(sc, points):
    rows = []
    for p in points:
        row = dict(p)
        for k, v in auxlayer.flatten(sc.with_overrides(p).run().summary).items():
            row.setdefault(k, v)
        rows.append(row)
    return pd.DataFrame(rows)


def same(a: pd.DataFrame, b: pd.DataFrame) -> None:
    pd.testing.assert_frame_equal(a[timeless_columns(a.columns)], b[timeless_columns(b.columns)], check_exact=True)


def test_grid_sweep_equals_a_loop_of_runs():
    sc = auxlayer.Scenario.from_file(PAPER, {"t_end": 5.0})
    betas = np.linspace(0, 6, 7)
    df = auxlayer.sweep(sc, {"auxiliary.beta": betas})
    assert len(df) == 7
    assert df.columns[0] == "auxiliary.beta"
    assert df["auxiliary.beta"].tolist() == betas.tolist()
    assert df["beta"].tolist() == betas.tolist()
    for col in [
        "events.physical.count", "events.auxiliary.count", "events.physical.min_interval",
        "events.auxiliary.min_interval", "final.leader_minus_avg", "conditions_held", "termination", "completed",
    ]:
        assert col in df.columns
    same(df, loop(sc, [{"auxiliary.beta": b} for b in betas]))


def test_cartesian_product_and_list_of_points():
    sc = auxlayer.Scenario.from_file(PAPER, {"t_end": 2.0})
    df = auxlayer.sweep(sc, {"auxiliary.beta": [1.0, 2.0], "trigger.c3": [0.05, 0.1, 0.2]})
    assert len(df) == 6
    assert df[["auxiliary.beta", "trigger.c3"]].values.tolist() == [
        [1.0, 0.05], [1.0, 0.1], [1.0, 0.2], [2.0, 0.05], [2.0, 0.1], [2.0, 0.2],
    ]
    pts = [{"auxiliary.beta": 0.0, "trigger": {"kind": "continuous"}}, {"auxiliary.beta": 3.0, "solver.method": "euler"}]
    df2 = auxlayer.sweep(sc, pts)
    assert df2["method"].tolist() == ["adaptive", "euler"]
    same(df2, loop(sc, pts))


def test_an_invalid_point_raises_a_scenario_error():
    sc = auxlayer.Scenario.from_file(PAPER, {"t_end": 1.0})
    with pytest.raises(auxlayer.ScenarioError) as e:
        auxlayer.sweep(sc, {"trigger.c1": [0.04, -1.0]})
    assert e.value.key == "trigger.c1"


def test_dask_local_cluster_equals_rayon():
    distributed = pytest.importorskip("distributed")
    sc = auxlayer.Scenario.from_file(PAPER, {"t_end": 5.0})
    grid = {"auxiliary.beta": np.linspace(0, 6, 13)}
    want = auxlayer.sweep(sc, grid)
    with distributed.LocalCluster(
        n_workers=2, threads_per_worker=1, processes=True, host="127.0.0.1", dashboard_address=None
    ) as cluster, distributed.Client(cluster) as client:
        got = auxlayer.sweep(sc, grid, client=client)
    same(got, want)


def _longest_gil_wait(work) -> tuple:
    """Runs `work` in a thread while this one wakes every millisecond; returns the
    longest gap between two wake-ups and the whole time. A call that kept the GIL would
    block this thread for all of it."""
    import threading
    import time

    th = threading.Thread(target=work)
    t0 = time.perf_counter()
    th.start()
    gaps, last = [], t0
    while th.is_alive():
        time.sleep(0.001)
        now = time.perf_counter()
        gaps.append(now - last)
        last = now
    th.join()
    return max(gaps), time.perf_counter() - t0


def test_run_and_sweep_release_the_gil():
    euler = auxlayer.Scenario.from_file(PAPER, {"solver.method": "euler", "solver.dt": 5e-6})
    longest, total = _longest_gil_wait(euler.run)
    assert total > 0.05
    assert longest < 0.5 * total, (longest, total)
    sc = auxlayer.Scenario.from_file(PAPER)
    longest, total = _longest_gil_wait(lambda: auxlayer.sweep(sc, {"auxiliary.beta": np.linspace(0.5, 6, 24)}))
    assert total > 0.05
    assert longest < 0.5 * total, (longest, total)
