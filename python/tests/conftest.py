"""Shared fixtures: the repository, its scenarios, and the `auxlayer` command line built
from the same workspace (to compare with)."""

from __future__ import annotations

import json
import os
import pathlib
import subprocess
from typing import Any, Dict, List

import pytest

REPO = pathlib.Path(__file__).resolve().parents[2]
SCENARIOS = REPO / "scenarios"
PAPER = SCENARIOS / "paper-simulation.toml"


def _cli_path() -> pathlib.Path:
    path = pathlib.Path(os.environ.get("AUXLAYER_CLI", REPO / "target" / "release" / "auxlayer"))
    if not path.exists():
        subprocess.run(["cargo", "build", "-q", "--release", "-p", "auxlayer-cli"], cwd=REPO, check=True)
    return path


@pytest.fixture(scope="session")
def cli() -> pathlib.Path:
    """The `auxlayer` binary."""
    return _cli_path()


def run_cli(cli: pathlib.Path, *args: str) -> subprocess.CompletedProcess:
    return subprocess.run([str(cli), *args], capture_output=True, text=True, cwd=REPO)


def sets(overrides: List[str]) -> List[str]:
    out: List[str] = []
    for o in overrides:
        out += ["--set", o]
    return out


def without_times(summary: Dict[str, Any]) -> Dict[str, Any]:
    """A summary without its wall times (which differ between two runs)."""
    s = json.loads(json.dumps(summary))
    s.get("stats", {}).pop("solve_s", None)
    return s


def timeless_columns(columns) -> List[str]:
    return [c for c in columns if not c.endswith("solve_s")]
