"""The example script runs, and reproduce writes the paper's outputs."""

from __future__ import annotations

import subprocess
import sys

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
