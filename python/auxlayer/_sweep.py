"""Sweeps: many runs of one scenario with different overrides, in parallel in Rust
(rayon) or on a Dask cluster; and the paper's reproduction."""

from __future__ import annotations

import itertools
import json
import math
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


def _axis(key: str, v: Any) -> List[Any]:
    """The values of one key of a grid: a list, tuple, range, NumPy array or other
    iterable gives its items; a single value (a number, a string, a boolean, a NumPy
    scalar) is a one-point axis. A string is one value, never its characters."""
    if isinstance(v, np.ndarray):
        vals = v.tolist() if v.ndim > 0 else [v.item()]
    elif isinstance(v, (str, bytes, bool, int, float, np.generic)):
        vals = [v.item() if isinstance(v, np.generic) else v]
    elif v is None:
        raise TypeError(f"grid[{key!r}] is None: expected a value or a list of values for {key!r}")
    elif isinstance(v, Mapping):
        vals = [dict(v)]
    else:
        try:
            vals = list(v)
        except TypeError:
            raise TypeError(
                f"grid[{key!r}] = {v!r} ({type(v).__name__}): expected a value or a list of values for {key!r}"
            ) from None
    if not vals:
        raise ValueError(f"grid[{key!r}] is empty: give at least one value for {key!r}")
    return vals


def points(grid: Grid) -> List[Dict[str, Any]]:
    """The runs of a grid: a dict of key -> values gives their cartesian product (the
    last key varying fastest; a single value, ``{"auxiliary.beta": 2.5}``, is one
    point on its axis); a list of override dicts is taken as it is."""
    if isinstance(grid, Mapping):
        if not grid:
            raise ValueError(
                "grid is an empty dict: give at least one key and its values, e.g. {'auxiliary.beta': [1.0, 2.5]}"
                " (to run the scenario once, sc.run())"
            )
        keys = list(grid)
        for k in keys:
            if not isinstance(k, str):
                raise TypeError(f"grid key {k!r} ({type(k).__name__}): expected a dotted scenario key such as 'auxiliary.beta'")
        values = [_axis(k, grid[k]) for k in keys]
        return [dict(zip(keys, combo)) for combo in itertools.product(*values)]
    if isinstance(grid, (str, bytes)) or not isinstance(grid, Iterable):
        raise TypeError(
            f"grid = {grid!r} ({type(grid).__name__}): expected a dict of key -> values or a list of override dicts"
        )
    out = []
    for i, p in enumerate(grid):
        if not isinstance(p, Mapping):
            raise TypeError(f"grid[{i}] = {p!r}: a sweep point must be a dict of overrides, not {type(p).__name__}")
        out.append(dict(p))
    if not out:
        raise ValueError("grid is an empty list: give at least one point (a dict of overrides)")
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
    ``{"auxiliary.beta": np.linspace(0, 6, 61)}`` (a single value is one point on its
    axis), or a list of override dicts. A grid with no point (an empty dict or list, or an empty list of values)
    raises ``ValueError``; a value that is neither raises ``TypeError``, naming its key.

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
    if isinstance(sweep_points, bool) or not isinstance(sweep_points, (int, np.integer)):
        raise TypeError(f"sweep_points = {sweep_points!r} ({type(sweep_points).__name__}): expected an integer of at least 3 (beta = 0 and two values above it)")
    if sweep_points < 3:
        raise AuxlayerError(f"sweep_points = {sweep_points}: expected an integer of at least 3 (beta = 0 and two values above it)")
    sweep_points = int(sweep_points)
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
    ``link_messages``, ``links_every_step`` (``True`` where ``link_messages`` counts
    solver steps times directed links, for a protocol that uses its links at every
    step, not values sent), ``coupled_every_step`` (``True`` where the layers are
    coupled at every step, ``[trigger] kind = "continuous"``: ``events`` is 0 and counts
    nothing), ``trusted_compromised_fraction`` and ``termination`` (its kind).
    The scenario's ``[protocol]`` parameters (``f``, ``c0``, ``c1``, ``alpha``) are used by
    every protocol that has them."""
    import pandas as pd

    if protocols is None:
        kinds = list(PROTOCOLS)
    elif isinstance(protocols, str):
        kinds = [protocols]  # one protocol, not its letters
    else:
        kinds = list(protocols)
    if not kinds:
        raise ValueError("protocols is empty: name at least one, e.g. ['auxiliary', 'w-msr']")
    for k in kinds:
        if k not in PROTOCOLS:
            raise ValueError(f"protocols: {k!r} is not a protocol: expected one of {', '.join(PROTOCOLS)}")
    if isinstance(band, bool) or not isinstance(band, (int, float, np.integer, np.floating)):
        raise TypeError(f"band = {band!r} ({type(band).__name__}): expected a number > 0")
    if not (math.isfinite(band) and band > 0):
        raise ValueError(f"band = {band!r}: expected a finite number > 0 (the settling band, max_i |x_i - x0|)")
    rows = json.loads(_native.compare(scenario._native, kinds, float(band)))
    for r in rows:
        r["termination"] = r["termination"]["kind"]
    return pd.DataFrame(rows)
