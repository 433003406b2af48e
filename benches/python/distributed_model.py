"""The per-agent ("distributed") dynamic trigger on large graphs, shared by
scipy_distributed.py and scipy_sparse_euler.py.

A scenario is read from the same TOML file the Rust simulator reads (see
scenarios/bench/). Single-integrator followers on an undirected graph with unit
weights; the leader x0 is heard by the pinned agents. The auxiliary layer uses the
mirror design H = K = G = A = -(L + B), Px = Pz = I, D = G 1 = -b.

Each physical agent i and each auxiliary agent i has its own trigger and its own
internal variable:

    x'     = A x + beta K zbar + b x0 + d(x)
    z'     = H z - beta G xbar + beta D x0
    eta_i' = -eta_i + sigma1 (x_i - xbar_i)^2
    nu_i'  = -nu_i  + sigma2 (z_i - zbar_i)^2

Physical agent i sends x_i when (x_i - xbar_i)^2 >= alpha_x (eta_i + Omega_i), with
alpha_x = c2 / (beta ||Pz G||^2 + sigma1 c2); auxiliary agent i sends z_i when
(z_i - zbar_i)^2 >= alpha_z (nu_i + mu_i), alpha_z = c1 / (beta ||Px K||^2 + sigma2 c1).
A send replaces only that agent's component of the held sample. Every agent sends at
t = 0 (not counted).

The random generators reproduce the Rust crate's SplitMix64 bit for bit, so a seeded
graph or initial state is the same agent for agent in both implementations.
"""

import json
import math
import tomllib

import numpy as np
import scipy.sparse as sp
from scipy.sparse.csgraph import connected_components
from scipy.sparse.linalg import eigsh
from scipy.spatial import cKDTree

MASK64 = (1 << 64) - 1
GAMMA = 0x9E3779B97F4A7C15
MIX1 = 0xBF58476D1CE4E5B9
MIX2 = 0x94D049BB133111EB

# Dense eigenvalues up to this many agents, Lanczos (eigsh) above.
DENSE_EIG_MAX = 2000


# --------------------------------------------------------------------------- RNG

class SplitMix64:
    """SplitMix64 (Steele, Lea and Flood, 2014), identical to crates/auxlayer/src/rng.rs."""

    def __init__(self, seed):
        self.state = seed & MASK64

    def next_u64(self):
        self.state = (self.state + GAMMA) & MASK64
        z = self.state
        z = ((z ^ (z >> 30)) * MIX1) & MASK64
        z = ((z ^ (z >> 27)) * MIX2) & MASK64
        return z ^ (z >> 31)

    def next_f64(self):
        """Uniform in [0, 1): the top 53 bits times 2^-53."""
        return (self.next_u64() >> 11) * (1.0 / (1 << 53))

    def f64_array(self, n):
        """The next n values of next_f64() as an array (vectorised, same numbers)."""
        k = np.arange(1, n + 1, dtype=np.uint64)
        with np.errstate(over="ignore"):
            z = np.uint64(self.state) + k * np.uint64(GAMMA)  # wraps mod 2^64
            self.state = int(z[-1]) if n else self.state
            z = (z ^ (z >> np.uint64(30))) * np.uint64(MIX1)
            z = (z ^ (z >> np.uint64(27))) * np.uint64(MIX2)
            z = z ^ (z >> np.uint64(31))
        return (z >> np.uint64(11)).astype(np.float64) * (1.0 / (1 << 53))


# ------------------------------------------------------------------------ graphs

def ring_edges(n):
    """Edges (i, i+1) for i < n-1 and (n-1, 0), 0-based."""
    if n < 3:
        raise ValueError(f"a ring needs at least 3 agents, got {n}")
    i = np.arange(n - 1)
    return np.concatenate([i, [0]]), np.concatenate([i + 1, [n - 1]])


def random_geometric_points(n, seed):
    """Agent i's position is (next_f64(), next_f64()), drawn for i = 0..n-1 in order."""
    return SplitMix64(seed).f64_array(2 * n).reshape(n, 2)


def random_geometric_edges(n, radius, seed, numbering="draw"):
    """Edge {i, j} iff dx^2 + dy^2 < radius^2, with dx = px_i - px_j as the Rust code.
    numbering = "cells" numbers the points cell by cell of the Rust generator's grid
    (cells row by row, draw order within a cell), as `numbering = "cells"` does there."""
    if not (radius > 0.0 and math.isfinite(radius)):
        raise ValueError(f"random-geometric radius must be positive, got {radius}")
    pts = random_geometric_points(n, seed)
    if numbering == "cells":
        width = radius * (1.0 + 1e-9)
        per_side = min(max(math.floor(1.0 / width), 1), max(math.ceil(math.sqrt(n)), 1))
        cell_of = lambda v: np.minimum((v * float(per_side)).astype(np.int64), per_side - 1)
        cell = cell_of(pts[:, 1]) * per_side + cell_of(pts[:, 0])
        pts = pts[np.argsort(cell, kind="stable")]
    elif numbering != "draw":
        raise ValueError(f"physical.graph.numbering: unknown {numbering!r} (draw, cells)")
    # Candidate pairs from a k-d tree with a slightly larger radius, then the exact
    # strict test in the same floating-point operations as the Rust generator.
    pairs = cKDTree(pts).query_pairs(radius * (1.0 + 1e-9), output_type="ndarray")
    if pairs.size == 0:
        return np.zeros(0, dtype=np.int64), np.zeros(0, dtype=np.int64)
    i, j = np.minimum(pairs[:, 0], pairs[:, 1]), np.maximum(pairs[:, 0], pairs[:, 1])
    dx = pts[i, 0] - pts[j, 0]
    dy = pts[i, 1] - pts[j, 1]
    keep = dx * dx + dy * dy < radius * radius
    return i[keep], j[keep]


def graph_edges(spec):
    """(n, i, j): agent count and 0-based undirected edges of a [physical].graph table."""
    kind = spec.get("kind")
    if kind == "ring":
        _check_keys("physical.graph", spec, {"kind", "agents"})
        n = int(spec["agents"])
        return (n, *ring_edges(n))
    if kind == "random-geometric":
        _check_keys("physical.graph", spec, {"kind", "agents", "radius", "seed"}, {"numbering"})
        n = int(spec["agents"])
        return (
            n,
            *random_geometric_edges(
                n, float(spec["radius"]), int(spec["seed"]), spec.get("numbering", "draw")
            ),
        )
    raise ValueError(f"physical.graph.kind: unknown {kind!r} (ring, random-geometric)")


def laplacian(n, i, j):
    """Graph Laplacian (unit weights) as CSR."""
    ones = np.ones(i.size)
    adj = sp.coo_matrix((np.concatenate([ones, ones]),
                         (np.concatenate([i, j]), np.concatenate([j, i]))), shape=(n, n))
    adj = adj.tocsr()
    adj.sum_duplicates()
    adj.data[:] = 1.0  # a repeated edge still has weight 1
    deg = np.asarray(adj.sum(axis=1)).ravel()
    return (sp.diags(deg) - adj).tocsr()


def is_connected(n, i, j):
    adj = sp.coo_matrix((np.ones(i.size), (i, j)), shape=(n, n))
    return connected_components(adj, directed=False)[0] == 1


# ----------------------------------------------------------------- initial states

def uniform_initial(n, low, high, seed):
    """x_i = low + (high - low) * next_f64() for i = 0..n-1, one generator."""
    return low + (high - low) * SplitMix64(seed).f64_array(n)


def initial_vector(field, value, n):
    """A [..].initial value: a scalar, a list of n numbers, or a uniform table."""
    if isinstance(value, dict):
        if value.get("kind") != "uniform":
            raise ValueError(f"{field}.kind: unknown {value.get('kind')!r} (uniform)")
        _check_keys(field, value, {"kind", "low", "high", "seed"})
        return uniform_initial(n, float(value["low"]), float(value["high"]),
                               int(value["seed"]))
    if isinstance(value, list):
        if len(value) != n:
            raise ValueError(f"{field}: {len(value)} values for {n} agents")
        return np.array(value, dtype=float)
    return np.full(n, float(value))


# ------------------------------------------------------------------------- norms

def spectral_norm(a):
    """||A||_2 of a symmetric matrix: its largest |eigenvalue|."""
    n = a.shape[0]
    if n <= DENSE_EIG_MAX:
        return float(np.max(np.abs(np.linalg.eigvalsh(a.toarray()))))
    v0 = np.ones(n)  # a fixed start vector keeps the value reproducible run to run
    # Three eigenvalues, not one: with k = 1 and this start vector, ARPACK returned the
    # second largest |eigenvalue| (39.1504 instead of 39.2036) on rgg-1e4 numbered by
    # cells, whose two largest are close.
    vals = eigsh(a, k=3, which="LM", v0=v0, tol=0.0, return_eigenvectors=False)
    return float(np.abs(vals).max())


def frobenius_norm(a):
    return float(np.sqrt(np.sum(a.data * a.data)))


def matrix_norm(a, kind):
    if kind == "spectral":
        return spectral_norm(a)
    if kind == "frobenius":
        return frobenius_norm(a)
    raise ValueError(f"trigger.norm: unknown {kind!r} (spectral, frobenius)")


# ---------------------------------------------------------------------- scenario

TOP_KEYS = {"name", "t_end", "physical", "auxiliary", "attack", "trigger", "solver",
            "output"}
PHYSICAL_KEYS = {"graph", "pinned", "leader", "initial"}
AUXILIARY_KEYS = {"beta", "design", "initial"}
TRIGGER_KEYS = {"kind", "c1", "c2", "c3", "sigma1", "sigma2", "omega", "mu", "norm",
                "split"}
TRIGGER_OPTIONAL = {"eta0", "nu0"}
OUTPUT_KEYS = {"record_events", "record_dt", "agents"}


def _check_keys(field, table, required, optional=frozenset()):
    if not isinstance(table, dict):
        raise ValueError(f"{field}: expected a table")
    unknown = set(table) - required - set(optional)
    missing = required - set(table)
    if unknown:
        raise ValueError(f"{field}: unknown key(s) {sorted(unknown)}")
    if missing:
        raise ValueError(f"{field}: missing key(s) {sorted(missing)}")


class Scenario:
    """Everything the two scripts need, built from a scenario file.

    Attributes: n, a (CSR, = H = K = G), b (pinned indicator), x0, x_ad (None without
    attack), beta, sigma1, sigma2, alpha_x, alpha_z, omega_i, mu_i, eta0_i, nu0_i
    (per-agent values after the split), x_init, z_init, t_end, solver (dict).
    """

    def __init__(self, path):
        with open(path, "rb") as f:
            doc = tomllib.load(f)
        self.path = str(path)
        _check_keys("scenario", doc, TOP_KEYS - {"output"}, {"output"})
        self.name = str(doc["name"])
        self.t_end = float(doc["t_end"])

        phys = doc["physical"]
        _check_keys("physical", phys, PHYSICAL_KEYS)
        self.graph_spec = dict(phys["graph"])
        self.n, ei, ej = graph_edges(phys["graph"])
        self.edges = ei.size
        n = self.n
        self.connected = is_connected(n, ei, ej)
        lap = laplacian(n, ei, ej)
        self.degree = lap.diagonal().copy()
        self.b = np.zeros(n)
        for p in phys["pinned"]:
            if not 1 <= int(p) <= n:
                raise ValueError(f"physical.pinned: agent {p} outside 1..{n}")
            self.b[int(p) - 1] = 1.0
        if not self.b.any():
            raise ValueError("physical.pinned: at least one agent must hear the leader")
        self.x0 = float(phys["leader"])
        self.x_init = initial_vector("physical.initial", phys["initial"], n)
        self.a = (-(lap + sp.diags(self.b))).tocsr()
        self.a.sort_indices()

        aux = doc["auxiliary"]
        _check_keys("auxiliary", aux, AUXILIARY_KEYS)
        if aux["design"] != "mirror":
            raise ValueError(f"auxiliary.design: only 'mirror' is supported, "
                             f"got {aux['design']!r}")
        self.beta = float(aux["beta"])
        self.z_init = initial_vector("auxiliary.initial", aux["initial"], n)

        att = doc["attack"]
        if att.get("kind") == "none":
            _check_keys("attack", att, {"kind"})
            self.x_ad = None
        elif att.get("kind") == "offset":
            _check_keys("attack", att, {"kind", "target"})
            self.x_ad = float(att["target"])
        else:
            raise ValueError(f"attack.kind: unknown {att.get('kind')!r} (none, offset)")

        trig = doc["trigger"]
        _check_keys("trigger", trig, TRIGGER_KEYS, TRIGGER_OPTIONAL)
        if trig["kind"] != "distributed":
            raise ValueError(f"trigger.kind: expected 'distributed', got {trig['kind']!r}")
        self.c1, self.c2, self.c3 = (float(trig[k]) for k in ("c1", "c2", "c3"))
        self.sigma1, self.sigma2 = float(trig["sigma1"]), float(trig["sigma2"])
        self.omega, self.mu = float(trig["omega"]), float(trig["mu"])
        self.norm_kind = trig["norm"]
        self.split = trig["split"]
        eta0, nu0 = float(trig.get("eta0", 0.0)), float(trig.get("nu0", 0.0))
        if self.split == "per-agent":
            share = 1.0
        elif self.split == "equal":
            share = 1.0 / n
        else:
            raise ValueError(f"trigger.split: unknown {self.split!r} (per-agent, equal)")
        self.omega_i = np.full(n, self.omega * share)
        self.mu_i = np.full(n, self.mu * share)
        self.eta0_i = np.full(n, eta0 * share)
        self.nu0_i = np.full(n, nu0 * share)

        # Mirror design: Pz G = Px K = A.
        self.norm_a = matrix_norm(self.a, self.norm_kind)
        self.alpha_x = self.c2 / (self.beta * self.norm_a ** 2 + self.sigma1 * self.c2)
        self.alpha_z = self.c1 / (self.beta * self.norm_a ** 2 + self.sigma2 * self.c1)

        solver = doc["solver"]
        method = solver.get("method")
        if method == "adaptive":
            _check_keys("solver", solver, {"method", "rtol", "atol"}, {"max_events", "agent_events"})
        elif method == "euler":
            _check_keys("solver", solver, {"method", "dt"}, {"max_events"})
        else:
            raise ValueError(f"solver.method: unknown {method!r} (adaptive, euler)")
        self.solver = dict(solver)

        out = doc.get("output", {})
        _check_keys("output", out, set(), OUTPUT_KEYS)
        self.output = dict(out)

        # Constant parts of the right-hand side.
        self.bx0 = self.b * self.x0  # b x0
        self.dx0 = -self.beta * self.bx0  # beta D x0 with D = A 1 = -b

    # The physical layer's drift without the inter-layer term.
    def drift_x(self, x):
        """A x + b x0 + d(x). Under the offset attack this is x_ad 1 - x."""
        if self.x_ad is None:
            return self.a @ x + self.bx0
        return self.x_ad - x

    def rhs(self, x, z, eta, nu, xbar, zbar):
        """(x', z', eta', nu') of the per-agent event-triggered system."""
        ex = x - xbar
        ez = z - zbar
        dx = self.drift_x(x) + self.beta * (self.a @ zbar)
        dz = self.a @ z - self.beta * (self.a @ xbar) + self.dx0
        deta = self.sigma1 * ex * ex - eta
        dnu = self.sigma2 * ez * ez - nu
        return dx, dz, deta, dnu

    def summary(self):
        """Scenario facts worth printing next to the results."""
        return {
            "scenario": self.name,
            "agents": self.n,
            "edges": int(self.edges),
            "mean_degree": float(self.degree.mean()),
            "connected": bool(self.connected),
            "norm": self.norm_kind,
            "norm_A": self.norm_a,
            "alpha_x": self.alpha_x,
            "alpha_z": self.alpha_z,
            "split": self.split,
            "omega": self.omega,
            "mu": self.mu,
        }


def dumps(obj):
    """One JSON line; numpy scalars and arrays converted."""
    def convert(v):
        if isinstance(v, np.ndarray):
            return v.tolist()
        if isinstance(v, np.generic):
            return v.item()
        raise TypeError(type(v))
    return json.dumps(obj, default=convert)
