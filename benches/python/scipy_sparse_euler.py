"""Fixed-step baseline for the per-agent trigger: forward Euler with scipy.sparse.

Usage: scipy_sparse_euler.py SCENARIO.toml [--repeat R] [--t-end T] [--dt DT]

The paper's method: every step advances y <- y + dt f(t, y) (x, z, eta, nu together,
f evaluated on the pre-step state), then checks every agent's condition on the
post-step state. Physical agent i sends when

    (x_i - xbar_i)^2 - alpha_x (eta_i + Omega_i) >= -1e-12 * alpha_x (eta_i + Omega_i)

(the same for auxiliary agent i with z, nu, alpha_z, mu_i); each agent whose condition
holds sends at the post-step time (n + 1) dt, replacing its own component of the held
sample. Agents firing at the same step all send: nothing else decides ties. The step
that ends at t_end is not checked. The matrix-vector products are CSR; the terms
beta K zbar and beta G xbar are recomputed only after a step in which that layer sent.

Prints one JSON line: events per layer, a final-state summary (x_avg, the first 5 x),
steps, wall time, time per step, and the longest run of consecutive steps at which one
agent sent (per layer). The scenario's [output] keys are accepted and not used here.
"""

import argparse
import statistics
import time

import numpy as np

import distributed_model as dm

SLACK = 1e-12


class Runs:
    """Events, minimum intervals and the longest consecutive-step run of one layer."""

    def __init__(self, n):
        self.count = np.zeros(n, dtype=np.int64)
        self.last_step = np.full(n, -1, dtype=np.int64)  # the send at t = 0 ends step -1
        self.run = np.zeros(n, dtype=np.int64)
        self.max_run = 0
        self.max_run_agent = None
        self.min_gap_steps = None

    def record(self, idx, step):
        """Agents idx sent at the end of step `step` (0-based), i.e. at (step + 1) dt."""
        gaps = step - self.last_step[idx]
        consecutive = (gaps == 1) & (self.count[idx] > 0)  # runs ignore the t = 0 send
        self.run[idx] = np.where(consecutive, self.run[idx] + 1, 1)
        k = int(np.argmax(self.run[idx]))
        if self.run[idx[k]] > self.max_run:
            self.max_run = int(self.run[idx[k]])
            self.max_run_agent = int(idx[k]) + 1
        g = int(gaps.min())
        if self.min_gap_steps is None or g < self.min_gap_steps:
            self.min_gap_steps = g
        self.last_step[idx] = step
        self.count[idx] += 1


def simulate(sc, t_end, dt):
    """Run [0, t_end] with forward Euler. Returns the two layers' Runs, the final
    state and the number of steps."""
    n = sc.n
    a = sc.a
    beta, s1, s2 = sc.beta, sc.sigma1, sc.sigma2
    thr_x0 = sc.alpha_x * sc.omega_i
    thr_z0 = sc.alpha_z * sc.mu_i
    ax, az = sc.alpha_x, sc.alpha_z

    x = sc.x_init.copy()
    z = sc.z_init.copy()
    eta = sc.eta0_i.copy()
    nu = sc.nu0_i.copy()
    xbar = x.copy()
    zbar = z.copy()
    kz = beta * (a @ zbar)  # beta K zbar
    gxb = -beta * (a @ xbar) + sc.dx0  # -beta G xbar + beta D x0
    phys, aux = Runs(n), Runs(n)
    steps = round(t_end / dt)
    for step in range(steps):
        ex = x - xbar
        ez = z - zbar
        dx = sc.drift_x(x) + kz
        dz = a @ z + gxb
        deta = s1 * ex * ex - eta
        dnu = s2 * ez * ez - nu
        x += dt * dx
        z += dt * dz
        eta += dt * deta
        nu += dt * dnu
        if step == steps - 1:  # a send at t_end is not counted
            break
        ex = x - xbar
        thr = ax * eta + thr_x0
        fire_x = np.flatnonzero(ex * ex - thr >= -SLACK * thr)
        ez = z - zbar
        thr = az * nu + thr_z0
        fire_z = np.flatnonzero(ez * ez - thr >= -SLACK * thr)
        if fire_x.size:
            xbar[fire_x] = x[fire_x]
            gxb = -beta * (a @ xbar) + sc.dx0
            phys.record(fire_x, step)
        if fire_z.size:
            zbar[fire_z] = z[fire_z]
            kz = beta * (a @ zbar)
            aux.record(fire_z, step)
    return phys, aux, x, z, steps


def layer_summary(runs, dt):
    return {
        "events": int(runs.count.sum()),
        "agents_that_sent": int(np.count_nonzero(runs.count)),
        "max_events_per_agent": int(runs.count.max()),
        "min_interval": None if runs.min_gap_steps is None else runs.min_gap_steps * dt,
        "max_consecutive_steps": runs.max_run,
        "max_consecutive_agent": runs.max_run_agent,
    }


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("scenario", help="scenario TOML file")
    parser.add_argument("--repeat", type=int, default=1, help="timed runs (median reported)")
    parser.add_argument("--t-end", type=float, default=None, help="override t_end")
    parser.add_argument("--dt", type=float, default=None,
                        help="step (default: the scenario's solver.dt)")
    args = parser.parse_args()

    start = time.perf_counter()
    sc = dm.Scenario(args.scenario)
    setup = time.perf_counter() - start
    t_end = sc.t_end if args.t_end is None else args.t_end
    dt = args.dt if args.dt is not None else sc.solver.get("dt")
    if dt is None:
        parser.error("the scenario's solver is not euler: give --dt")
    dt = float(dt)

    times, cpu = [], []
    for _ in range(args.repeat):
        start, start_cpu = time.perf_counter(), time.process_time()
        phys, aux, x, z, steps = simulate(sc, t_end, dt)
        times.append(time.perf_counter() - start)
        cpu.append(time.process_time() - start_cpu)
    seconds = statistics.median(times)

    p, q = layer_summary(phys, dt), layer_summary(aux, dt)
    result = {"method": "scipy-sparse-euler", **sc.summary(), "t_end": t_end, "dt": dt,
              "steps": steps, "setup_seconds": setup, "seconds": seconds,
              "cpu_seconds": statistics.median(cpu),
              "seconds_per_step": seconds / steps, "repeats": args.repeat,
              "physical_events": p["events"], "auxiliary_events": q["events"],
              "physical": p, "auxiliary": q,
              "x_avg": float(x.mean()), "x_first5": x[:5], "z_avg": float(z.mean()),
              "z_first5": z[:5]}
    print(dm.dumps(result))


if __name__ == "__main__":
    main()
