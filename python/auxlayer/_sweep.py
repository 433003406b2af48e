"""Sweeps: many runs of one scenario with different overrides, in parallel in Rust
(rayon) or on a Dask cluster; and the paper's reproduction."""

from __future__ import annotations

import itertools
import json
import os
import pathlib
import warnings
from typing import TYPE_CHECKING, Any, Dict, Iterable, List, Mapping, Optional, Sequence, Union

import numpy as np

from . import _native
from ._errors import AuxlayerError
from ._scenario import PathLike, Scenario, override_strings

if TYPE_CHECKING:  # pragma: no cover
    import pandas

Grid = Union[Mapping[str, Iterable[Any]], Sequence[Mapping[str, Any]]]


def points(grid: Grid) -> List[Dict[str, Any]]:
    """The runs of a grid: a dict of key -> values gives their cartesian product (the
    last key varying fastest); a list of override dicts is taken as it is."""
    if isinstance(grid, Mapping):
        keys = list(grid)
        values = [list(np.asarray(v).tolist()) if isinstance(v, np.ndarray) else list(v) for v in grid.values()]
        return [dict(zip(keys, combo)) for combo in itertools.product(*values)]
    out = []
    for p in grid:
        if not isinstance(p, Mapping):
            raise TypeError(f"a sweep point must be a dict of overrides, not {type(p).__name__}")
        out.append(dict(p))
    return out


def flatten(summary: Mapping[str, Any]) -> Dict[str, Any]:
    """The scalar fields of a summary with dotted names (``events.physical.count``,
    ``final.leader_minus_avg``, ``termination.kind``, ...), plus ``termination`` (its
    kind), ``completed``, ``conditions_held`` (all of them) and ``conditions_failed``
    (how many fail). Lists (per-agent values) are left out."""
    row: Dict[str, Any] = {}

    def walk(prefix: str, v: Any) -> None:
        if isinstance(v, Mapping):
            for k, x in v.items():
                walk(f"{prefix}.{k}" if prefix else str(k), x)
        elif v is None or isinstance(v, (bool, int, float, str)):
            row[prefix] = v

    walk("", {k: v for k, v in summary.items() if k != "conditions"})
    kind = summary["termination"]["kind"]
    row["termination"] = kind
    row["completed"] = kind == "completed"
    conds = summary.get("conditions", [])
    row["conditions_held"] = all(c["holds"] for c in conds)
    row["conditions_failed"] = sum(not c["holds"] for c in conds)
    return row


def _plain(v: Any) -> Any:
    if isinstance(v, np.ndarray):
        return v.tolist()
    if isinstance(v, np.generic):
        return v.item()
    return v


def _summary_of_toml(text: str) -> str:
    """Runs one scenario given as TOML (on a Dask worker); returns its summary JSON."""
    import auxlayer  # the worker's own installation

    return auxlayer.Scenario.from_toml(text)._native.run().summary_json


def sweep(scenario: Scenario, grid: Grid, *, client: Any = None) -> "pandas.DataFrame":
    """Runs ``scenario`` once per point of ``grid`` and returns one row per run: the
    overrides, then the summary's scalar fields (see :func:`flatten`).

    ``grid`` is a dict of key -> values (cartesian product), e.g.
    ``{"auxiliary.beta": np.linspace(0, 6, 61)}``, or a list of override dicts.

    Without ``client`` the runs go in parallel in Rust (rayon, all cores) with the GIL
    released. With ``client`` a ``dask.distributed.Client``, every run is shipped as its
    scenario TOML to the cluster's workers (which must have ``auxlayer`` installed) and
    the rows are gathered into the same DataFrame. An invalid point raises before any
    run starts on a cluster."""
    import pandas as pd

    pts = [{k: _plain(v) for k, v in p.items()} for p in points(grid)]
    if client is None:
        summaries = _native.sweep(scenario._native, [override_strings(p) for p in pts])
    else:
        texts = [scenario.with_overrides(p).to_toml() for p in pts]
        futures = client.map(_summary_of_toml, texts, pure=False)
        summaries = client.gather(futures)
    rows = []
    for p, s in zip(pts, summaries):
        row = dict(p)
        for k, v in flatten(json.loads(s)).items():
            row.setdefault(k, v)
        rows.append(row)
    return pd.DataFrame(rows)


def reproduce(
    out_dir: PathLike = "out/paper",
    sweep_points: int = 61,
    scenarios: Optional[PathLike] = None,
) -> pathlib.Path:
    """Reproduces the paper's simulation section into ``out_dir``, as
    ``auxlayer reproduce --out OUT_DIR``: every figure (PNG, SVG), Table I, the
    trade-off sweep, the robot experiment and ``report.html``. ``scenarios`` is a folder
    with the paper scenarios in place of the built-in copies. Warns when a run stopped
    early (the CLI's exit status 3). Returns the output folder."""
    if sweep_points < 2:
        raise AuxlayerError(f"--sweep-points must be at least 2 (got {sweep_points})")
    out = pathlib.Path(out_dir)
    complete = _native.reproduce(os.fspath(out), sweep_points, None if scenarios is None else os.fspath(scenarios))
    if not complete:
        warnings.warn("reproduce: some runs stopped early (see report.html)", RuntimeWarning, stacklevel=2)
    return out


#: The protocols ``compare`` runs when none are named.
PROTOCOLS = ("auxiliary", "none", "w-msr", "et-w-msr")


def compare(
    scenario: Scenario, protocols: Optional[Sequence[str]] = None, *, band: float = 0.05
) -> "pandas.DataFrame":
    """Runs ``scenario`` under each protocol (same graph, attack, initial state, horizon
    and solver; in parallel in Rust), as ``auxlayer compare``, and returns one row per
    protocol: ``final_error`` and ``mean_error_last_tenth`` (``max_i |x_i - x0|``),
    ``settle_time`` (from when it stays within ``band``), ``events``,
    ``link_messages``, ``trusted_compromised_fraction`` and ``termination`` (its kind).
    The scenario's ``[protocol]`` parameters (``f``, ``c0``, ``c1``, ``alpha``) are used by
    every protocol that has them."""
    import pandas as pd

    kinds = list(PROTOCOLS if protocols is None else protocols)
    if not kinds:
        raise ValueError("protocols is empty: name at least one, e.g. ['auxiliary', 'w-msr']")
    rows = json.loads(_native.compare(scenario._native, kinds, float(band)))
    for r in rows:
        r["termination"] = r["termination"]["kind"]
    return pd.DataFrame(rows)
