"""`Result.plot()` with some agents recorded (`[output] agents`): it draws the recorded
agents under their own numbers, and the summary does not depend on which are recorded."""

from __future__ import annotations

import pytest

from conftest import PAPER, REPO


def _labels(ax):
    return ax.get_legend_handles_labels()[1]


def test_plot_draws_the_recorded_agents_under_their_numbers(tmp_path):
    matplotlib = pytest.importorskip("matplotlib")
    matplotlib.use("Agg")
    import auxlayer

    every = auxlayer.Scenario.from_file(PAPER, {"t_end": 2.0}).run()
    some = auxlayer.Scenario.from_file(PAPER, {"t_end": 2.0, "output.agents": [2, 4]}).run()
    assert some.recorded_agents == [2, 4]
    assert every.recorded_agents == [1, 2, 3, 4, 5]
    fig = some.plot(tmp_path / "some.png")
    x, z = fig.axes[:2]
    assert _labels(x)[:2] == ["x2", "x4"], _labels(x)
    assert _labels(z)[:2] == ["z2", "z4"], _labels(z)
    # x_avg is every agent's mean, as in the command line's states.png, also when only
    # two agents are recorded: the same curve as the run that records them all.
    avg = "x_avg (mean of all 5 agents)"
    assert avg in _labels(x), _labels(x)
    mean = [l for l in x.get_lines() if l.get_label() == avg][0]
    full = [l for l in every.plot().axes[0].get_lines() if l.get_label() == "x_avg"][0]
    assert (mean.get_ydata() == full.get_ydata()).all()
    assert (full.get_ydata() == every.arrays()["x"].mean(axis=1)).all()
    # Each line is its own agent's state.
    assert (x.get_lines()[1].get_ydata() == every.arrays()["x"][:, 3]).all()
    # The summary is every agent's.
    tail = "max_abs_error_last_tenth"
    assert some.summary["final"][tail] == every.summary["final"][tail]


def test_plot_of_some_robots(tmp_path):
    matplotlib = pytest.importorskip("matplotlib")
    matplotlib.use("Agg")
    import auxlayer

    path = REPO / "scenarios" / "paper-robots-attack.toml"
    res = auxlayer.Scenario.from_file(path, {"t_end": 1.0, "output.agents": [3]}).run()
    fig = res.plot(tmp_path / "robots.png")
    assert _labels(fig.axes[0])[0] == "x3", _labels(fig.axes[0])
    assert res.arrays()["x"].shape[1] == 1
