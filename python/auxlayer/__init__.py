"""auxlayer: resilient consensus of multi-agent systems under false-data-injection
attacks, with an auxiliary layer of virtual agents and event-triggered communication
between the layers (Purohit and Jain), from Python.

    >>> import auxlayer, numpy as np
    >>> sc = auxlayer.Scenario.from_file("scenarios/paper-simulation.toml")
    >>> sc = sc.with_overrides({"auxiliary.beta": 2.5, "trigger.norm": "spectral"})
    >>> auxlayer.check(sc)["conditions"]          # the theorems' conditions, with numbers
    >>> res = sc.run()                            # the GIL is released while it simulates
    >>> res.summary["events"]["physical"]["count"]
    >>> res.trajectory                            # pandas.DataFrame: t, x1..xN, z1..zN, ...
    >>> res.events                                # pandas.DataFrame: t, layer, agent
    >>> res.arrays()["x"]                         # numpy array, rows x N
    >>> df = auxlayer.sweep(sc, {"auxiliary.beta": np.linspace(0, 6, 61)})

Scenario keys are the scenario file's (see the project's README); agents are numbered
from 1. Errors are :class:`ScenarioError` (with ``.key``, ``.value``, ``.expected``) and
:class:`DesignError`, with the messages of the ``auxlayer`` command line.
"""

from ._errors import AuxlayerError, DesignError, GuardError, ScenarioError
from ._native import __version__
from ._plot import log_ticks, number
from ._scenario import Result, Scenario, check, toml_value
from ._sweep import PROTOCOLS, compare, flatten, reproduce, sweep

__all__ = [
    "AuxlayerError",
    "DesignError",
    "GuardError",
    "Result",
    "Scenario",
    "ScenarioError",
    "__version__",
    "PROTOCOLS",
    "check",
    "compare",
    "flatten",
    "log_ticks",
    "number",
    "reproduce",
    "sweep",
    "toml_value",
]
