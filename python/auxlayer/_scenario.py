"""Scenarios, runs and design checks."""

from __future__ import annotations

import json
import re
import math
import os
from typing import TYPE_CHECKING, Any, Dict, Iterable, List, Mapping, Optional, Union

import numpy as np

from . import _native
from ._errors import GuardError
from ._plot import number

if TYPE_CHECKING:  # pragma: no cover
    import pandas
    from matplotlib.figure import Figure

#: Overrides: a mapping of dotted scenario keys to values (``{"auxiliary.beta": 2.5}``),
#: or ``key=value`` strings with TOML values exactly as the CLI's ``--set``.
Overrides = Union[Mapping[str, Any], Iterable[str], None]

PathLike = Union[str, "os.PathLike[str]"]


def _toml_key(k: str) -> str:
    bare = k != "" and all(c.isalnum() or c in "-_" for c in k) and k.isascii()
    return k if bare else json.dumps(k, ensure_ascii=False)


def toml_value(v: Any) -> str:
    """A Python value written as a TOML value (numbers, strings, booleans, lists,
    tables; NumPy scalars and arrays too)."""
    if isinstance(v, np.ndarray):
        v = v.tolist()
    elif isinstance(v, np.generic):
        v = v.item()
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, int):
        return str(v)
    if isinstance(v, float):
        if math.isnan(v):
            return "nan"
        return repr(v)  # shortest round trip; 'inf', '-inf' and '1e-05' are TOML
    if isinstance(v, str):
        return json.dumps(v, ensure_ascii=False)
    if isinstance(v, Mapping):
        return "{ " + ", ".join(f"{_toml_key(str(k))} = {toml_value(x)}" for k, x in v.items()) + " }"
    if isinstance(v, (list, tuple)):
        return "[" + ", ".join(toml_value(x) for x in v) + "]"
    raise TypeError(f"{v!r} ({type(v).__name__}) cannot be written as a TOML value")


def override_strings(overrides: Overrides) -> List[str]:
    """Overrides as the CLI's ``key=value`` strings."""
    if overrides is None:
        return []
    if isinstance(overrides, str):
        return [overrides]
    if isinstance(overrides, Mapping):
        out = []
        for k, v in overrides.items():
            if not isinstance(k, str):
                raise TypeError(f"overrides key {k!r} ({type(k).__name__}): expected a dotted scenario key such as 'auxiliary.beta'")
            try:
                out.append(f"{k}={toml_value(v)}")
            except TypeError as e:
                raise TypeError(f"overrides[{k!r}]: {e}") from None
        return out
    if isinstance(overrides, bytes) or not isinstance(overrides, Iterable):
        raise TypeError(
            f"overrides = {overrides!r} ({type(overrides).__name__}): expected a dict of key -> value or 'key=value' strings"
        )
    out = []
    for o in overrides:
        if not isinstance(o, str):
            raise TypeError(f"override {o!r} ({type(o).__name__}): expected a 'key=value' string (or pass a dict of key -> value)")
        out.append(o)
    return out


def _json_default(v: Any) -> Any:
    if isinstance(v, np.ndarray):
        return v.tolist()
    if isinstance(v, np.generic):
        return v.item()
    raise TypeError(f"{v!r} ({type(v).__name__}) cannot be written as a TOML value")


class Scenario:
    """A validated scenario: a scenario file (TOML) with overrides, checked once.

    Build one with :meth:`from_file`, :meth:`from_toml` or :meth:`from_dict`; derive
    variants with :meth:`with_overrides` (a new scenario; this one is unchanged).
    Invalid input raises :class:`~auxlayer.ScenarioError` or
    :class:`~auxlayer.DesignError` with the CLI's message.
    """

    __slots__ = ("_native",)

    def __init__(self, native: "_native.NativeScenario") -> None:
        self._native = native

    @classmethod
    def from_file(cls, path: PathLike, overrides: Overrides = None) -> "Scenario":
        """Reads a scenario file, applies ``overrides`` and validates, as
        ``auxlayer run PATH --set KEY=VALUE ...`` does. Named after the file's stem when
        it has no ``name``."""
        return cls(_native.NativeScenario.from_path(os.fspath(path), override_strings(overrides)))

    @classmethod
    def from_toml(cls, text: str, name: str = "scenario", overrides: Overrides = None) -> "Scenario":
        """Parses scenario text (TOML); ``name`` is used when the text has none."""
        return cls(_native.NativeScenario.from_toml(text, name, "<string>", override_strings(overrides)))

    @classmethod
    def from_dict(cls, data: Mapping[str, Any], name: str = "scenario", overrides: Overrides = None) -> "Scenario":
        """Builds a scenario from nested dicts with the file's keys, e.g.
        ``{"t_end": 20.0, "physical": {"edges": [[1, 2]], ...}, ...}``."""
        text = _native.toml_from_json(json.dumps(data, default=_json_default))
        return cls(_native.NativeScenario.from_toml(text, name, "<dict>", override_strings(overrides)))

    def with_overrides(self, overrides: Overrides) -> "Scenario":
        """A new scenario with ``overrides`` applied after this one's, validated again:
        ``sc.with_overrides({"auxiliary.beta": 2.5, "trigger.norm": "spectral"})``.
        A key the scenario format does not have raises :class:`ScenarioError`."""
        return Scenario(self._native.with_overrides(override_strings(overrides)))

    @property
    def name(self) -> str:
        """The scenario's name."""
        return self._native.name

    @property
    def agents(self) -> int:
        """Agents per layer (N)."""
        return self._native.agents

    @property
    def overrides(self) -> List[str]:
        """The overrides applied, in order, as ``key=value`` strings."""
        return list(self._native.overrides)

    def to_toml(self) -> str:
        """The effective scenario (after overrides) as TOML, with its name: what
        ``auxlayer run`` writes as ``scenario.toml``. ``Scenario.from_toml`` of it is the
        same scenario."""
        return self._native.to_toml()

    def check(self) -> Dict[str, Any]:
        """The design checked against the theorems' conditions; see :func:`check`."""
        return json.loads(self._native.check())

    def run(self, raise_on_guard: bool = False) -> "Result":
        """Simulates (the GIL is released meanwhile) and summarizes.

        A run stopped early by a numerical guard returns a result whose
        ``termination`` says why (``completed`` is False), unless ``raise_on_guard``,
        which raises :class:`GuardError` (with the result as ``.result``)."""
        res = Result(self, self._native.run())
        if raise_on_guard and not res.completed:
            raise GuardError(f"the run stopped early: {res.diagnosis}", res)
        return res

    def __reduce__(self) -> Any:
        return (_from_toml_named, (self.to_toml(), self.name))

    def __repr__(self) -> str:
        extra = f", overrides={self.overrides!r}" if self.overrides else ""
        return f"<auxlayer.Scenario {self.name!r}: {self.agents} agents{extra}>"


def _attack_target(scenario: Scenario) -> Optional[float]:
    """The offset attack's target ``x_ad``, or None for any other attack."""
    # The [attack] table of the scenario's TOML, as `to_toml` writes it (one key a line).
    m = re.search(r"^\[attack\]\n((?:[^\[\n][^\n]*\n)*)", scenario.to_toml(), re.M)
    keys = dict(re.findall(r"^(\w+) = (.+)$", m.group(1), re.M)) if m else {}
    return float(keys["target"]) if keys.get("kind") == '"offset"' and "target" in keys else None


def _is_robot(scenario: Scenario) -> bool:
    """Whether the agents are robots on circles (their states are angles, in rad)."""
    text = scenario.to_toml()
    section = re.search(r"^\[dynamics\]\s*$(.*?)(?=^\[|\Z)", text, re.M | re.S)
    return bool(section and re.search(r"^\s*kind\s*=\s*\"unicycle\"", section.group(1), re.M))


def _from_toml_named(text: str, name: str) -> Scenario:
    return Scenario.from_toml(text, name)


class Result:
    """The results of one run.

    Attributes:
        scenario: the scenario that was run.
        summary: the content of ``summary.json`` as a dict (events per layer, final
            state, bounds, conditions, attack, integration counters).
    """

    __slots__ = ("scenario", "summary", "_native", "_matrix", "_trajectory", "_events")

    def __init__(self, scenario: Scenario, native: "_native.NativeRun") -> None:
        self.scenario = scenario
        self._native = native
        self.summary: Dict[str, Any] = json.loads(native.summary_json)
        self._matrix: Optional[np.ndarray] = None
        self._trajectory: Optional["pandas.DataFrame"] = None
        self._events: Optional["pandas.DataFrame"] = None

    @property
    def termination(self) -> Dict[str, Any]:
        """Why the run ended: ``{"kind": "completed"}`` or a guard with its numbers."""
        return self.summary["termination"]

    @property
    def completed(self) -> bool:
        """Whether the run reached ``t_end``."""
        return self.termination.get("kind") == "completed"

    @property
    def diagnosis(self) -> str:
        """The termination in words."""
        return self.summary["diagnosis"]

    @property
    def solve_s(self) -> float:
        """Wall time of the simulation alone, seconds (``stats.solve_s`` where the
        summary has it)."""
        stats = self.summary.get("stats", {})
        return float(stats["solve_s"]) if "solve_s" in stats else self._native.solve_s

    @property
    def columns(self) -> List[str]:
        """Trajectory columns: ``t, x1..xN, z1..zN, eta, nu, [px1, py1, ...], d_norm``."""
        return list(self._native.columns)

    @property
    def recorded_agents(self) -> List[int]:
        """The recorded agents (``[output] agents``, all by default), 1-based, in the
        order of the columns of ``x`` and ``z`` in :meth:`arrays`."""
        return [
            int(c[1:]) for c in self._native.columns if c.startswith("x") and c[1:].isdigit()
        ]

    def to_mcap(self, path: Union[str, "os.PathLike[str]"]) -> None:
        """Writes the run as an MCAP recording of ROS 2 messages (the topics of
        ``auxlayer run --mcap``: both layers' states, the internal variables, the
        attack's magnitude, the events and, for robots, ``/robot<i>/pose``), which
        Foxglove, Lichtblick, PlotJuggler and Rerun open. Log times are the UNIX epoch
        plus the run time."""
        self.scenario._native.write_mcap(self._native, os.fspath(path))

    def matrix(self) -> np.ndarray:
        """The trajectory as one float64 array, ``rows x len(columns)``."""
        if self._matrix is None:
            flat = np.frombuffer(self._native.trajectory(), dtype=np.float64)
            self._matrix = flat.reshape(self._native.rows, len(self._native.columns))
        return self._matrix

    def arrays(self) -> Dict[str, np.ndarray]:
        """The trajectory as NumPy arrays (views of :meth:`matrix`, no copy): ``t``,
        ``eta``, ``nu``, ``d_norm`` (rows), ``x`` and ``z`` (rows x recorded agents, in the
        order of :attr:`recorded_agents`), and for robots ``px``, ``py`` (rows x N, every
        robot); plus ``event_t`` (events)."""
        m = self.matrix()
        cols = list(self.columns)

        def block(prefix: str) -> list:
            # Columns `<prefix><i>` (recorded agents, in order); they are contiguous.
            return [
                k
                for k, c in enumerate(cols)
                if c.startswith(prefix) and c[len(prefix) :].isdigit()
            ]

        def span(idx: list) -> np.ndarray:
            return m[:, idx[0] : idx[-1] + 1] if idx else m[:, 0:0]

        out = {"t": m[:, 0], "x": span(block("x")), "z": span(block("z")), "d_norm": m[:, -1]}
        # Internal variables: one per layer (`eta`, `nu`), one per recorded agent
        # (`eta<i>`, `nu<i>`), or none (rules without them).
        for name in ("eta", "nu"):
            if name in cols:
                out[name] = m[:, cols.index(name)]
            elif block(name):
                out[name] = span(block(name))
        px, py = block("px"), block("py")
        if px and py:
            out["px"] = m[:, px]
            out["py"] = m[:, py]
        out["event_t"] = np.frombuffer(self._native.event_times(), dtype=np.float64)
        return out

    @property
    def trajectory(self) -> "pandas.DataFrame":
        """The trajectory as a DataFrame with :attr:`columns` (one row per record time
        and per event), as ``trajectory.csv``."""
        if self._trajectory is None:
            import pandas as pd

            self._trajectory = pd.DataFrame(self.matrix(), columns=self.columns, copy=False)
        return self._trajectory

    @property
    def events(self) -> "pandas.DataFrame":
        """The transmissions after ``t = 0``: columns ``t``, ``layer``
        (``"physical"``/``"auxiliary"``) and ``agent`` (1-based, pandas' nullable
        ``Int64``: ``<NA>`` for a layer-wide rule's sample, as ``events.csv`` leaves it
        empty and ``pandas.read_csv(..., dtype={"agent": "Int64"})`` reads it)."""
        if self._events is None:
            import pandas as pd

            agents = np.asarray(self._native.event_agents(), dtype=np.int64)
            self._events = pd.DataFrame(
                {
                    "t": np.frombuffer(self._native.event_times(), dtype=np.float64),
                    "layer": pd.Categorical(self._native.event_layers(), categories=["physical", "auxiliary"]),
                    "agent": pd.arrays.IntegerArray(agents, mask=agents == 0),
                }
            )
        return self._events

    def plot(self, path: Optional[PathLike] = None) -> "Figure":
        """Draws the states ``x_i``, ``z_i`` and the leader against time, and the
        events of each layer, with matplotlib (an optional dependency: ``pip install
        "./python[plot]"``); saves to ``path`` when given. Returns the figure."""
        try:
            import matplotlib.pyplot as plt
        except ModuleNotFoundError as e:
            raise ModuleNotFoundError(
                'Result.plot() needs matplotlib, an optional dependency of auxlayer: '
                'pip install "./python[plot]" (from the repository) or pip install matplotlib',
                name=e.name,
            ) from e

        a = self.arrays()
        s = self.summary
        # The recorded agents (`[output] agents`), each under its own number.
        ids = self.recorded_agents
        unit = "rad" if _is_robot(self.scenario) else "-"
        suffix = " rad" if unit == "rad" else ""
        fig, (ax1, ax2, ax3) = plt.subplots(
            3, 1, sharex=True, figsize=(9, 7), gridspec_kw={"height_ratios": [3, 3, 1]},
            constrained_layout=True,
        )
        leader = s["final"]["leader_minus_avg"] + s["final"]["x_avg"]
        labelled = len(ids) <= 10  # beyond, a legend of every agent would be longer than the plot
        for k, i in enumerate(ids):
            color = f"C{(i - 1) % 10}"
            ax1.plot(a["t"], a["x"][:, k], lw=1, color=color, label=f"x{i}" if labelled else None)
            ax2.plot(a["t"], a["z"][:, k], lw=1, color=color, label=f"z{i}" if labelled else None)
        # As the command line's states.png: x_avg (the mean of every agent, recorded or
        # not) dash-dotted, the leader dashed and the attacker's target dotted, each named
        # in the legend by `number`.
        x_avg = np.frombuffer(self._native.x_avg(), dtype=np.float64)
        if len(x_avg) != len(a["t"]):
            x_avg = a["x"].mean(axis=1)
        n = self.scenario.agents
        avg = "x_avg" if len(ids) == n else f"x_avg (mean of all {n} agents)"
        ax1.plot(a["t"], x_avg, color="k", ls="-.", lw=2.5, label=avg)
        ax1.axhline(leader, color="k", ls="--", lw=1, label=f"leader x0 = {number(leader)}{suffix}")
        target = _attack_target(self.scenario)
        if target is not None:
            ax1.axhline(target, color="k", ls=":", lw=1.5,
                        label=f"attacker's target x_ad = {number(target)}{suffix}")
        ax1.set_title("Physical layer: states x_i", fontsize="medium")
        ax2.set_title("Auxiliary layer: states z_i", fontsize="medium")
        ax1.set_ylabel(f"physical state x_i [{unit}]")
        ax2.set_ylabel(f"auxiliary state z_i [{unit}]")
        for ax in (ax1, ax2):
            if ax.get_legend_handles_labels()[0]:
                # Beside the plot, where it hides no curve.
                ax.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), borderaxespad=0.0,
                          fontsize="small")
        ev = self.events
        for k, layer in enumerate(["physical", "auxiliary"]):
            t = ev["t"][ev["layer"] == layer]
            ax3.plot(t, np.full(len(t), k), "|", ms=8, color=f"C{k}")
        ax3.set_yticks([0, 1])
        ax3.set_yticklabels(["physical", "auxiliary"])
        ax3.set_ylim(-0.5, 1.5)
        ax3.set_ylabel("events")
        ax3.set_xlabel("time t [s]")
        e = s["events"]
        title = (
            f"{self.scenario.name}: beta = {s['beta']:g}, {s['trigger']} trigger, "
            f"{e['physical']['count']} physical and {e['auxiliary']['count']} auxiliary events"
        )
        if not self.completed:
            title += f"\n{self.diagnosis}"
        fig.suptitle(title, fontsize="medium")
        if path is not None:
            fig.savefig(os.fspath(path))
        return fig

    def __repr__(self) -> str:
        e = self.summary["events"]
        return (
            f"<auxlayer.Result {self.scenario.name!r}: {self.diagnosis}; "
            f"{e['physical']['count']} physical, {e['auxiliary']['count']} auxiliary events>"
        )


def check(scenario: Union[Scenario, PathLike], overrides: Overrides = None) -> Dict[str, Any]:
    """The design checked against the theorems' conditions, without simulating: the
    content of ``auxlayer check --json`` (design quantities, norms, the trigger,
    ``conditions`` with ``name``, ``holds`` and ``detail``, and the bounds).

    ``scenario`` is a :class:`Scenario` or a path to a scenario file."""
    if not isinstance(scenario, Scenario):
        scenario = Scenario.from_file(scenario, overrides)
    elif overrides:
        scenario = scenario.with_overrides(overrides)
    return scenario.check()
