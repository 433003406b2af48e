"""The paper's simulation section from Python, notebook style (each `# %%` is a cell).

Run as a script from anywhere in a clone, with matplotlib (`pip install "./python[plot]"`):

    python python/examples/paper.py --out tradeoff.png

It prints Table I (smallest inter-event times against beta, the paper's and ours, with
the paper's forward Euler at dt = 10⁻⁵), sweeps beta over [0, 6] with the adaptive
integrator (the trade-off between events and accuracy), and saves one figure. Numbers
are written as the command line writes them (`number` below), so that they can be set
beside `auxlayer reproduce`'s.
"""

# %% Setup
from __future__ import annotations

import argparse
import pathlib
import time

try:
    import matplotlib
except ModuleNotFoundError as e:
    raise SystemExit('this example draws with matplotlib: pip install "./python[plot]"') from e

matplotlib.use("Agg")  # files only; in a notebook, drop this line
import matplotlib.pyplot as plt
import numpy as np
import pandas as pd

import auxlayer


def number(v) -> str:
    """`v` as the command line writes every number: six significant digits, trailing
    zeros dropped, plain from 1e-3 to 1e4, otherwise a power of ten (`7.63982×10⁻⁴`)."""
    if v is None or (isinstance(v, float) and np.isnan(v)):
        return "-"
    v = float(v)
    if np.isinf(v):
        return "inf" if v > 0 else "-inf"
    if v == 0:
        return "0"
    mant, exp = f"{v:.5e}".split("e")  # rounded to six digits, the exponent adjusted
    e = int(exp)

    def trim(s: str) -> str:
        s = s.rstrip("0").rstrip(".") if "." in s else s
        return "0" if s == "-0" else s

    if 1e-3 <= abs(float(mant)) * 10.0**e < 1e4:
        return trim(f"{v:.{max(0, 5 - e)}f}")
    sup = str(e).translate(str.maketrans("-0123456789", "⁻⁰¹²³⁴⁵⁶⁷⁸⁹"))
    m = trim(mant)
    return f"10{sup}" if m == "1" else f"-10{sup}" if m == "-1" else f"{m}×10{sup}"


HERE = pathlib.Path(__file__).resolve().parent
parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
parser.add_argument("--scenarios", type=pathlib.Path, default=HERE.parents[1] / "scenarios" / "paper",
                    help="the paper scenarios (beta1.toml, beta2.5.toml, beta5.toml)")
parser.add_argument("--out", type=pathlib.Path, default=pathlib.Path("paper-tradeoff.png"),
                    help="the figure to write (PNG, SVG or PDF by its extension)")
parser.add_argument("--points", type=int, default=61, help="beta values in the sweep over [0, 6]")
args = parser.parse_args()

# %% Table I: smallest inter-event time against beta (forward Euler, dt = 10⁻⁵, as the paper)
PAPER = {  # Table I of the paper, seconds
    1.0: (0.01243, 0.00566),
    2.5: (0.00449, 0.00301),
    5.0: (0.00201, 0.00155),
}
rows = []
for beta, (paper_x, paper_z) in PAPER.items():
    sc = auxlayer.Scenario.from_file(args.scenarios / f"beta{beta:g}.toml")
    res = sc.run()
    ev = res.summary["events"]
    rows.append({
        "beta": beta,
        "paper physical": paper_x,
        "ours physical": ev["physical"]["min_interval"],
        "paper auxiliary": paper_z,
        "ours auxiliary": ev["auxiliary"]["min_interval"],
        "events (physical / auxiliary)": f"{ev['physical']['count']} / {ev['auxiliary']['count']}",
        "Theorem 2 bound (physical)": res.summary["bounds"]["miet_physical"],
    })
table1 = pd.DataFrame(rows).set_index("beta")
table1.index = table1.index.map(number)
with pd.option_context("display.width", 200, "display.max_columns", 20, "display.float_format", number):
    print("Table I: smallest inter-event time (s) against beta")
    print(table1)

# %% The trade-off over beta: Table I's beta = 5 scenario with the adaptive integrator,
# continuous coupling at beta = 0 (no inter-layer link), as `auxlayer reproduce` does.
base = auxlayer.Scenario.from_file(args.scenarios / "beta5.toml", {"solver.method": "adaptive"})
betas = np.round(np.linspace(0.0, 6.0, args.points), 9)
points = [{"auxiliary.beta": b, **({"trigger": {"kind": "continuous"}} if b == 0 else {})} for b in betas]
t0 = time.perf_counter()
sweep = auxlayer.sweep(base, points)
elapsed = time.perf_counter() - t0
sweep["events"] = sweep["events.physical.count"] + sweep["events.auxiliary.count"]
sweep["|x0 - x_avg|"] = sweep["final.leader_minus_avg"].abs()
# Two checks, as different as their names are alike:
# - "constraints_hold" is the column of reproduce's sweep.csv: only Theorem 1's
#   constraints on the constants, c3 + c1*beta < lmin(Q_x) and c2*beta < lmin(Q_z)
#   (n/a at beta = 0, continuous coupling). They hold up to the beta where c3 + c1*beta
#   or c2*beta reaches its lmin (report.html gives that beta for the sweep).
# - "all_conditions_hold" is the sweep's `conditions_held`: every condition a run
#   reports, among them eps > ||P_x||^2 max||d||^2 / c3 against the attack the run
#   observed. The paper's eps covers a far smaller ||d|| than its offset attack injects,
#   so this is "no" at every beta > 0 (see the failing conditions printed below).
# Both are written yes / no (n/a where a check does not apply).
CONSTRAINTS = ("c3 + c1*beta < lmin(Q_x)", "c2*beta < lmin(Q_z)")


def constraints_hold(beta: float) -> str:
    if beta == 0:
        return "n/a"
    conds = base.with_overrides({"auxiliary.beta": beta}).check()["conditions"]
    return "yes" if all(c["holds"] for c in conds if c["name"] in CONSTRAINTS) else "no"


sweep["constraints_hold"] = [constraints_hold(b) for b in sweep["auxiliary.beta"]]


def yes_no(held) -> str:
    return "n/a" if held is None or held != held else ("yes" if held else "no")


sweep["all_conditions_hold"] = [yes_no(h) for h in sweep["conditions_held"]]
print(f"\nThe beta trade-off: {len(sweep)} runs in {number(elapsed)} s")
cols = ["auxiliary.beta", "events.physical.count", "events.auxiliary.count", "|x0 - x_avg|",
        "constraints_hold", "all_conditions_hold"]
print(sweep[cols].iloc[:: max(1, len(sweep) // 12)].to_string(index=False, float_format=number))
# Why all_conditions_hold is "no" for beta > 0, on the sweep's own scenario (Table I's
# beta = 5 constants, whose eps and c3 the numbers below are of), at its own beta.
base_run = base.run()
base_beta = base_run.summary["beta"]
failing = [c for c in base_run.summary["conditions"] if not c["holds"]]
for c in failing:
    print(f"  fails at beta = {number(base_beta)} (beta5.toml): {c['name']}: {c['detail']}")

# %% One figure: events and the consensus error against beta
fig, ax1 = plt.subplots(figsize=(8, 5), constrained_layout=True)
ax1.plot(sweep["auxiliary.beta"], sweep["events.physical.count"], label="physical events")
ax1.plot(sweep["auxiliary.beta"], sweep["events.auxiliary.count"], label="auxiliary events")
ax1.set_xlabel("inter-layer gain beta [-]")
ax1.set_ylabel(f"events in {res.summary['t_end']:g} s [-]")  # the beta = 5 run's horizon
ax2 = ax1.twinx()
ax2.semilogy(sweep["auxiliary.beta"], sweep["|x0 - x_avg|"], "k--", label="|x0 - x_avg| at t_end")
ax2.set_ylabel("|x0 - x_avg| at t_end [-]")
auxlayer.log_ticks(ax2)  # ticks as the command line's log axes write them: 2, 3, 5, not 2×10⁰
lines = ax1.get_legend_handles_labels()[0] + ax2.get_legend_handles_labels()[0]
# Above the plot, where it hides no curve.
ax1.legend(lines, [ln.get_label() for ln in lines], loc="lower left", bbox_to_anchor=(0.0, 1.02, 1.0, 0.1),
           mode="expand", ncol=3, borderaxespad=0.0, frameon=False)
fig.suptitle(f"Events against accuracy over beta ({len(sweep)} runs, Table I's beta = 5 constants, adaptive integrator)",
             fontsize="medium")
fig.savefig(args.out, dpi=120)
print(f"\nwrote {args.out}")
