"""The example script runs, and reproduce writes the paper's outputs."""

from __future__ import annotations

import subprocess
import sys

import pytest

import auxlayer
from conftest import REPO


def test_example_script_runs(tmp_path):
    fig = tmp_path / "tradeoff.png"
    p = subprocess.run(
        [sys.executable, str(REPO / "python" / "examples" / "paper.py"), "--out", str(fig)],
        capture_output=True, text=True, cwd=tmp_path, timeout=600,
    )
    assert p.returncode == 0, p.stderr
    assert "Table I" in p.stdout
    assert fig.stat().st_size > 10_000
    assert fig.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_reproduce_writes_the_report(tmp_path):
    out = auxlayer.reproduce(tmp_path / "paper", sweep_points=3)
    assert out == tmp_path / "paper"
    for f in ["report.html", "table1.csv", "sweep.csv"]:
        assert (out / f).is_file(), f
    assert len(list(out.glob("fig*.png"))) >= 5
    assert len((out / "sweep.csv").read_text().strip().splitlines()) == 1 + 3


def _legends_clear_of_axes(fig):
    """Every legend of the figure lies outside every axes' plot area (where it would hide
    curves), in display coordinates."""
    fig.canvas.draw()
    renderer = fig.canvas.get_renderer()
    boxes = [ax.get_window_extent(renderer) for ax in fig.axes]
    legends = [ax.get_legend() for ax in fig.axes if ax.get_legend() is not None]
    assert legends, "no legend"
    for leg in legends:
        lb = leg.get_window_extent(renderer)
        for ab in boxes:
            assert not lb.overlaps(ab), f"legend {lb} over the axes {ab}"


def test_example_figure_keeps_its_legend_off_the_curves_and_names_units(tmp_path, monkeypatch):
    matplotlib = pytest.importorskip("matplotlib")
    matplotlib.use("Agg")
    import runpy

    fig_path = tmp_path / "tradeoff.png"
    monkeypatch.setattr(sys, "argv", ["paper.py", "--out", str(fig_path), "--points", "13"])
    g = runpy.run_path(str(REPO / "python" / "examples" / "paper.py"), run_name="__main__")
    fig = g["fig"]
    _legends_clear_of_axes(fig)
    for ax in fig.axes:
        assert ax.get_ylabel().endswith("]"), ax.get_ylabel()
    assert fig.axes[0].get_xlabel() == "inter-layer gain beta [-]"
    assert "beta" in fig._suptitle.get_text()
    # Both checks of the sweep in one form.
    sweep = g["sweep"]
    for col in ("constraints_hold", "all_conditions_hold"):
        assert set(sweep[col]) <= {"yes", "no", "n/a"}, (col, set(sweep[col]))
    # The failing conditions are printed at the beta of the run they come from.
    assert g["base_beta"] == g["base_run"].summary["beta"] == 5.0


def test_result_plot_keeps_legends_off_the_curves_and_says_what_ran(tmp_path):
    matplotlib = pytest.importorskip("matplotlib")
    matplotlib.use("Agg")
    import auxlayer

    res = auxlayer.Scenario.from_file(REPO / "scenarios" / "paper" / "beta1.toml", {"t_end": 4.0}).run()
    fig = res.plot(tmp_path / "run.png")
    _legends_clear_of_axes(fig)
    x, z, ev = fig.axes[:3]
    assert x.get_ylabel() == "physical state x_i [-]"
    assert z.get_ylabel() == "auxiliary state z_i [-]"
    assert ev.get_xlabel() == "time t [s]"
    title = fig._suptitle.get_text()
    assert title != "completed" and "completed" not in title, title
    assert "beta = 1" in title and "events" in title, title
    labels = x.get_legend_handles_labels()[1]
    leader = next(lb for lb in labels if lb.startswith("leader x0 = "))
    assert len(leader) <= len("leader x0 = ") + 8, leader
    # The series of the command line's states.png: the states, x_avg, the leader and,
    # under the offset attack, the attacker's target (beta1.toml's x_ad = -5).
    assert labels[:5] == [f"x{i}" for i in range(1, 6)], labels
    assert "x_avg" in labels, labels
    assert "attacker's target x_ad = -5" in labels, labels
    assert leader == f"leader x0 = {auxlayer.number(float(leader.split(' = ')[1]))}", leader

    robots = auxlayer.Scenario.from_file(REPO / "scenarios" / "paper-robots-attack.toml", {"t_end": 2.0}).run()
    fig = robots.plot()
    assert fig.axes[0].get_ylabel() == "physical state x_i [rad]"
    leader = next(lb for lb in fig.axes[0].get_legend_handles_labels()[1] if lb.startswith("leader"))
    assert leader.endswith(" rad") and len(leader) <= len("leader x0 = ") + 8 + 4, leader


def test_log_ticks_write_every_tick_as_the_command_line_does():
    matplotlib = pytest.importorskip("matplotlib")
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import auxlayer

    assert [auxlayer.number(v) for v in (0.005, 0.05, 1.0, 7.338614, 1e-4, 3e-5, 2e4, -0.0)] == [
        "0.005", "0.05", "1", "7.33861", "10⁻⁴", "3×10⁻⁵", "2×10⁴", "0"]
    # paper.py's right axis: under a decade, where matplotlib writes 2×10⁰ ... 6×10⁰.
    for lo, hi in [(1.5, 7.0), (3e-5, 0.05), (0.002, 1.2)]:
        fig, ax = plt.subplots()
        ax.semilogy([0, 1], [lo, hi])
        auxlayer.log_ticks(ax)
        fig.canvas.draw()
        ticks = list(ax.yaxis.get_majorticklocs()) + list(ax.yaxis.get_minorticklocs())
        shown = [lb.get_text() for lb in ax.get_yticklabels() + ax.get_yticklabels(minor=True)]
        shown = [s for s in shown if s]
        assert shown, (lo, hi)
        for s in shown:
            assert "10⁰" not in s and "$" not in s, (lo, hi, shown)
        written = {auxlayer.number(t) for t in ticks}
        assert set(shown) <= written, (lo, hi, shown, written)
        plt.close(fig)
