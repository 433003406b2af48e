"""Plots benches/scale.json: time per (agent x simulated second) against N, per graph and
method (linear scaling is a flat line)."""
import json
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

rows = [r for r in json.load(open(sys.argv[1])) if "method" in r]
fig, ax = plt.subplots(1, 2, figsize=(10, 4))
for graph, style in (("rgg", "o-"), ("rgg-cells", "d-."), ("ring", "s--")):
    for method in ("euler", "adaptive"):
        pts = sorted((r["agents"], r) for r in rows if r["graph"] == graph and r["method"] == method)
        if not pts:
            continue
        n = [p[0] for p in pts]
        ax[0].loglog(n, [p[1]["solve_s"] for p in pts], style, label=f"{graph}, {method}")
        ax[1].semilogx(n, [p[1]["per_agent_second_us"] for p in pts], style, label=f"{graph}, {method}")
ax[0].set_xlabel("agents N")
ax[0].set_ylabel("solve time, s (T = 10 s)")
ax[1].set_xlabel("agents N")
ax[1].set_ylabel("time per agent x simulated second, us")
for a in ax:
    a.grid(True, which="both", alpha=0.3)
    a.legend(fontsize=8)
fig.suptitle("Distributed trigger, spectral norm, split = per-agent")
fig.tight_layout()
fig.savefig(sys.argv[2], dpi=120)
