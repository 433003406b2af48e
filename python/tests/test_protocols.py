"""W-MSR, ET-W-MSR and no defence against a plain NumPy implementation written from
their definitions (the same Euler step): final states within 1e-9, broadcast counts
equal; and ``auxlayer.compare`` as a DataFrame."""

from __future__ import annotations

import tomllib

import numpy as np
import pytest

import auxlayer
from conftest import PAPER, SCENARIOS

RING = SCENARIOS / "compare" / "ring10-compromised.toml"
BYZANTINE = SCENARIOS / "compare" / "ring10-byzantine.toml"


def graph(path):
    """Adjacency (unit weights), pinning gains, leader, initial states and the attack
    of a scenario file, read from its TOML."""
    with open(path, "rb") as f:
        sc = tomllib.load(f)
    p = sc["physical"]
    n = len(p["initial"])
    adj = np.zeros((n, n))
    for a, b in p["edges"]:
        adj[a - 1, b - 1] = adj[b - 1, a - 1] = 1.0
    pin = np.zeros(n)
    pin[[i - 1 for i in p["pinned"]]] = 1.0
    return adj, pin, p["leader"], np.array(p["initial"], float), sc.get("attack", {})


def received(adj, pin, x0, x, v, attack, t=0.0):
    """r[i, j]: what follower i receives from neighbour j (NaN where no link): the
    per-agent attack spread evenly over i's links, a links attack as written, a
    byzantine agent's value + slope t to each receiver (a later entry wins)."""
    n = len(x)
    r = np.where(adj > 0, v[None, :], np.nan)
    kind = attack.get("kind", "none")
    if kind == "offset":
        # d = -A x + x_ad 1 - x - B x0 with A = -(L + B).
        lap = np.diag(adj.sum(1)) - adj
        a = -(lap + np.diag(pin))
        d = -a @ x + attack["target"] - x - pin * x0
        deg = adj.sum(1)
        r = r + np.where(adj > 0, (d / deg)[:, None], 0.0)
    elif kind == "links":
        for link in attack["links"]:
            i, j = link["to"] - 1, link["from"] - 1
            r[i, j] += link.get("bias", 0.0)
    elif kind == "byzantine":
        for e in attack["agents"]:
            j = e["agent"] - 1
            to = np.flatnonzero(adj[j]) if e["to"] == "all" else [i - 1 for i in e["to"]]
            for i in to:
                r[i, j] = e["value"] + e.get("slope", 0.0) * t
    return r


def compromised(attack):
    """The byzantine agents, 0-based."""
    if attack.get("kind") != "byzantine":
        return []
    return sorted({e["agent"] - 1 for e in attack["agents"]})


def w_msr_input(own, values, f):
    """Trim the f largest of the values above own (all if fewer), the f smallest below;
    keep ties; sum the rest."""
    above = np.sort(values[values > own])
    below = np.sort(values[values < own])
    equal = values[values == own]
    kept = np.concatenate([below[min(f, len(below)):], equal, above[: max(len(above) - f, 0)]])
    return float(np.sum(kept - own))


def reference(path, kind, f, dt, t_end, c=(0.001, 0.5, 0.5)):
    adj, pin, x0, x, attack = graph(path)
    n = len(x)
    xhat = x.copy()
    c0, c1, alpha = c
    counts = np.zeros(n, int)
    t = 0.0
    tol = 1e-9 * dt
    while t < t_end - tol:
        end = min(t + dt, t_end)
        if t_end - end < tol:
            end = t_end
        h = end - t
        v = xhat if kind == "et-w-msr" else x
        r = received(adj, pin, x0, x, v, attack, t)
        u = np.zeros(n)
        for i in range(n):
            vals = r[i][~np.isnan(r[i])]
            if kind == "none":
                u[i] = float(np.sum(vals - x[i]))
            else:
                u[i] = w_msr_input(x[i], vals, f)
            u[i] += pin[i] * (x0 - x[i])
        x = x + h * u
        t = end
        if kind == "et-w-msr" and t < t_end:
            thr = c0 + c1 * np.exp(-alpha * t)
            fire = np.abs(x - xhat) - thr >= 0
            fire[compromised(attack)] = False
            xhat[fire] = x[fire]
            counts += fire
    return x, counts


CASES = [
    (PAPER, "w-msr", 1),
    (PAPER, "et-w-msr", 1),
    (PAPER, "none", 1),
    (RING, "w-msr", 1),
    (RING, "et-w-msr", 1),
    (RING, "w-msr", 2),
    (BYZANTINE, "w-msr", 1),
    (BYZANTINE, "et-w-msr", 1),
    (BYZANTINE, "none", 1),
]


@pytest.mark.parametrize("path,kind,f", CASES)
def test_protocols_agree_with_a_numpy_reference(path, kind, f):
    dt, t_end = 1e-3, 3.0
    sc = auxlayer.Scenario.from_file(
        path,
        {
            "protocol.kind": kind,
            "protocol.f": f,
            "solver.method": "euler",
            "solver.dt": dt,
            "t_end": t_end,
        },
    )
    res = sc.run()
    assert res.completed, res.diagnosis
    x_ref, counts = reference(path, kind, f, dt, t_end)
    x = np.array(res.summary["final_state"]["x"])
    assert np.max(np.abs(x - x_ref)) < 1e-9, (x, x_ref)
    per_agent = res.summary["events"]["physical"]["per_agent"]
    assert per_agent == counts.tolist()
    if kind == "et-w-msr":
        assert sum(per_agent) > 0
        assert len(res.events) == sum(per_agent)


def test_compare_returns_a_table_per_protocol():
    sc = auxlayer.Scenario.from_file(RING)
    df = auxlayer.compare(sc, ["auxiliary", "w-msr", "none"])
    assert list(df["protocol"]) == ["auxiliary", "w-msr", "none"]
    err = dict(zip(df["protocol"], df["final_error"]))
    assert err["w-msr"] < 0.05 < err["none"]
    assert (df["termination"] == "completed").all()
    # These three use their links at every solver step: link_messages counts steps.
    assert df["links_every_step"].tolist() == [True, True, True]
    # An unknown protocol is a bad argument, named before anything runs.
    with pytest.raises(ValueError, match="protocols: 'bogus' is not a protocol"):
        auxlayer.compare(sc, ["bogus"])


def test_compare_leaves_the_byzantine_agent_out_of_the_error():
    sc = auxlayer.Scenario.from_file(BYZANTINE)
    df = auxlayer.compare(sc, ["auxiliary", "w-msr", "none"])
    err = dict(zip(df["protocol"], df["final_error"]))
    assert err["w-msr"] < 0.05 < err["none"]
    res = auxlayer.Scenario.from_file(BYZANTINE, {"protocol.kind": "none"}).run()
    x = np.array(res.summary["final_state"]["x"])
    x0 = res.summary["leader"]
    honest = np.abs(np.delete(x, 5) - x0).max()
    assert res.summary["final_state"]["max_abs_error"] == honest
