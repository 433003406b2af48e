"""Measures the Python package against the library it binds (BENCHMARKS.md, section
"The Python package"):

1. `Scenario.run()` on the paper scenario: wall time in Python minus the Rust solve time
   of the same run (`Result.solve_s`), and what turning the results into NumPy arrays and
   DataFrames adds;
2. `auxlayer.sweep` of the 61-value beta grid against `auxlayer reproduce`'s own sweep
   (the same runs, timed by `cargo run --release -p auxlayer-py --example
   reproduce_sweep_timing`), alternating the two.

    python/.venv/bin/python python/benches/bench.py [--runs 201] [--repeats 7]
"""

from __future__ import annotations

import argparse
import json
import pathlib
import statistics
import subprocess
import time

import numpy as np

import auxlayer

REPO = pathlib.Path(__file__).resolve().parents[2]
p = argparse.ArgumentParser()
p.add_argument("--runs", type=int, default=201)
p.add_argument("--repeats", type=int, default=7)
args = p.parse_args()

# 1. The overhead of one run.
sc = auxlayer.Scenario.from_file(REPO / "scenarios" / "paper-simulation.toml")
for _ in range(5):
    sc.run()
over, solve, wall, arrays, frames = [], [], [], [], []
for _ in range(args.runs):
    t0 = time.perf_counter()
    res = sc.run()
    t1 = time.perf_counter()
    a = res.arrays()
    t2 = time.perf_counter()
    res.trajectory, res.events
    t3 = time.perf_counter()
    wall.append(t1 - t0)
    solve.append(res.solve_s)
    over.append((t1 - t0) - res.solve_s)
    arrays.append(t2 - t1)
    frames.append(t3 - t2)
ms = lambda v: f"{1e3 * statistics.median(v):.3f} ms"  # noqa: E731
print(f"run(): wall {ms(wall)}, Rust solve {ms(solve)}, overhead {ms(over)} "
      f"(p90 {1e3 * float(np.percentile(over, 90)):.3f} ms); arrays() {ms(arrays)}; "
      f"trajectory + events DataFrames {ms(frames)}; {res.matrix().shape[0]} rows, {len(res.events)} events")

# 2. The sweep, against reproduce's own.
base = auxlayer.Scenario.from_file(REPO / "scenarios" / "paper" / "beta5.toml", {"solver.method": "adaptive"})
betas = [round(6.0 * k / 60, 9) for k in range(61)]
points = [{"auxiliary.beta": b, **({"trigger": {"kind": "continuous"}} if b == 0 else {})} for b in betas]
subprocess.run(["cargo", "build", "-q", "--release", "-p", "auxlayer-py", "--example", "reproduce_sweep_timing"],
               cwd=REPO, check=True)
exe = REPO / "target" / "release" / "examples" / "reproduce_sweep_timing"
auxlayer.sweep(base, points)  # warm-up
py, rust = [], []
for _ in range(args.repeats):
    t0 = time.perf_counter()
    df = auxlayer.sweep(base, points)
    py.append(time.perf_counter() - t0)
    out = json.loads(subprocess.run([str(exe), "61", "1"], capture_output=True, text=True, check=True).stdout)
    rust.append(out["median"])
events = int((df["events.physical.count"] + df["events.auxiliary.count"]).sum())
assert events == out["events"], (events, out["events"])
print(f"sweep of 61 betas: auxlayer.sweep {statistics.median(py):.3f} s, reproduce's sweep "
      f"{statistics.median(rust):.3f} s, ratio {statistics.median(py) / statistics.median(rust):.2f} "
      f"({events} events; {out['threads']} threads; each median of {args.repeats}, alternating)")
print(f"  sweep times: {[round(v, 3) for v in py]}; reproduce: {[round(v, 3) for v in rust]}")
