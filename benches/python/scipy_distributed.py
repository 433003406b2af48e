"""Adaptive reference for the per-agent trigger: SciPy's DOP853 with 2N terminal events.

Usage: scipy_distributed.py SCENARIO.toml [--repeat R] [--t-end T]

The state is y = (x, z, eta, nu), 4N components. Physical agent i has the event
function g_i = (x_i - xbar_i)^2 - alpha_x (eta_i + Omega_i), auxiliary agent i the
function (z_i - zbar_i)^2 - alpha_z (nu_i + mu_i); all 2N are terminal with direction
+1. When one fires, the integration stops at the located root, the held samples are
updated and solve_ivp is restarted from the event state with the new held samples.

Simultaneous events: solve_ivp reports only the earliest root of a step. At that
instant the agent whose event stopped the integration sends, and so does every other
agent (of either layer) whose trigger function is within 1e-9 of its threshold,
g_j >= -1e-9 * alpha (eta_j + Omega_j): its root coincides with this one to the
solver's accuracy. A root located at t_end is not counted.

Prints one JSON line: events per layer, per-agent counts and minimum intervals
(the first interval measured from the send at t = 0), final x and z, wall time.
"""

import argparse
import statistics
import time

import numpy as np
from scipy.integrate import solve_ivp

import distributed_model as dm

SIMULTANEOUS_TOL = 1e-9
DEFAULT_RTOL = 1e-10
DEFAULT_ATOL = 1e-12


def make_events(n, alpha_x, alpha_z, omega_i, mu_i):
    """The 2N event functions g(t, y, xbar, zbar): physical 0..n-1, auxiliary n..2n-1."""
    events = []
    for i in range(n):
        ax, om = alpha_x, float(omega_i[i])
        ie = 2 * n + i

        def gx(t, y, xbar, zbar, kz, gxb, i=i, ie=ie, ax=ax, om=om):
            e = y[i] - xbar[i]
            return e * e - ax * (y[ie] + om)

        gx.terminal = True
        gx.direction = 1.0
        events.append(gx)
    for i in range(n):
        az, m = alpha_z, float(mu_i[i])
        iz, inu = n + i, 3 * n + i

        def gz(t, y, xbar, zbar, kz, gxb, iz=iz, inu=inu, i=i, az=az, m=m):
            e = y[iz] - zbar[i]
            return e * e - az * (y[inu] + m)

        gz.terminal = True
        gz.direction = 1.0
        events.append(gz)
    return events


def simulate(sc, t_end, rtol, atol):
    """Run [0, t_end]. Returns per-agent send counts, minimum intervals, the number of
    sends that joined another agent's event, and the final state."""
    n = sc.n
    a = sc.a
    beta = sc.beta
    s1, s2 = sc.sigma1, sc.sigma2

    def rhs(t, y, xbar, zbar, kz, gxb):
        # kz = beta K zbar and gxb = -beta G xbar + beta D x0 only change at events.
        x, z = y[:n], y[n:2 * n]
        ex = x - xbar
        ez = z - zbar
        out = np.empty(4 * n)
        out[:n] = sc.drift_x(x) + kz
        out[n:2 * n] = a @ z + gxb
        out[2 * n:3 * n] = s1 * ex * ex - y[2 * n:3 * n]
        out[3 * n:] = s2 * ez * ez - y[3 * n:]
        return out

    events = make_events(n, sc.alpha_x, sc.alpha_z, sc.omega_i, sc.mu_i)
    y = np.concatenate([sc.x_init, sc.z_init, sc.eta0_i, sc.nu0_i])
    xbar = y[:n].copy()
    zbar = y[n:2 * n].copy()
    count = np.zeros(2 * n, dtype=np.int64)  # physical 0..n-1, auxiliary n..2n-1
    last = np.zeros(2 * n)
    min_gap = np.full(2 * n, np.inf)
    joined = 0
    thr_const = np.concatenate([sc.alpha_x * sc.omega_i, sc.alpha_z * sc.mu_i])
    thr_coef = np.concatenate([np.full(n, sc.alpha_x), np.full(n, sc.alpha_z)])
    t = 0.0
    while t < t_end:
        kz = beta * (a @ zbar)
        gxb = -beta * (a @ xbar) + sc.dx0
        sol = solve_ivp(rhs, (t, t_end), y, method="DOP853", rtol=rtol, atol=atol,
                        events=events, args=(xbar, zbar, kz, gxb))
        if sol.status != 1:  # reached t_end without an event
            if sol.status != 0:
                raise RuntimeError(sol.message)
            y = sol.y[:, -1]
            break
        fired = next(k for k, te in enumerate(sol.t_events) if te.size)
        t = float(sol.t_events[fired][-1])
        y = sol.y_events[fired][-1].copy()
        if t >= t_end:  # a send exactly at t_end is not counted
            break
        # Simultaneous-event rule: every agent within 1e-9 of its threshold joins.
        e = np.concatenate([y[:n] - xbar, y[n:2 * n] - zbar])
        thr = thr_coef * y[2 * n:] + thr_const
        g = e * e - thr
        fire = g >= -SIMULTANEOUS_TOL * thr
        fire[fired] = True
        joined += int(fire.sum()) - 1
        idx = np.flatnonzero(fire)
        gaps = t - last[idx]
        min_gap[idx] = np.minimum(min_gap[idx], gaps)
        last[idx] = t
        count[idx] += 1
        px = idx[idx < n]
        pz = idx[idx >= n] - n
        xbar[px] = y[px]
        zbar[pz] = y[n + pz]
    return count, min_gap, joined, y


def finite_or_none(values):
    return [float(v) if np.isfinite(v) else None for v in values]


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("scenario", help="scenario TOML file")
    parser.add_argument("--repeat", type=int, default=1, help="timed runs (median reported)")
    parser.add_argument("--t-end", type=float, default=None, help="override t_end")
    args = parser.parse_args()

    sc = dm.Scenario(args.scenario)
    t_end = sc.t_end if args.t_end is None else args.t_end
    if sc.solver["method"] == "adaptive":
        rtol, atol = float(sc.solver["rtol"]), float(sc.solver["atol"])
    else:
        rtol, atol = DEFAULT_RTOL, DEFAULT_ATOL
    n = sc.n

    times, cpu = [], []
    for _ in range(args.repeat):
        start, start_cpu = time.perf_counter(), time.process_time()
        count, min_gap, joined, y = simulate(sc, t_end, rtol, atol)
        times.append(time.perf_counter() - start)
        cpu.append(time.process_time() - start_cpu)

    result = {"method": "scipy-dop853-distributed", **sc.summary(), "t_end": t_end,
              "rtol": rtol, "atol": atol, "seconds": statistics.median(times),
              "cpu_seconds": statistics.median(cpu),
              "repeats": args.repeat,
              "physical_events": int(count[:n].sum()),
              "auxiliary_events": int(count[n:].sum()),
              "joined_events": joined,
              "min_interval_physical": finite_or_none([min_gap[:n].min()])[0],
              "min_interval_auxiliary": finite_or_none([min_gap[n:].min()])[0],
              "physical_events_per_agent": count[:n],
              "auxiliary_events_per_agent": count[n:],
              "min_interval_physical_per_agent": finite_or_none(min_gap[:n]),
              "min_interval_auxiliary_per_agent": finite_or_none(min_gap[n:]),
              "x_avg": float(y[:n].mean()),
              "final_x": y[:n], "final_z": y[n:2 * n]}
    print(dm.dumps(result))


if __name__ == "__main__":
    main()
