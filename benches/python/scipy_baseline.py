"""Adaptive baseline: SciPy's DOP853 with terminal event functions.

Each layer's trigger function is a terminal event (direction +1). When one fires the
integration stops at the located event, the layer's held sample is updated (and the
other layer's too if its trigger is within the simultaneous-event tolerance), and
solve_ivp is restarted from the event state. This repeats until t_end.
"""

import argparse
import time

import numpy as np
from scipy.integrate import solve_ivp

import model

RTOL = 1e-10
ATOL = 1e-12


def rhs(t, y, xbar, zbar):
    return model.rhs(y, xbar, zbar)


def event_x(t, y, xbar, zbar):
    return model.trigger_x(y, xbar)


def event_z(t, y, xbar, zbar):
    return model.trigger_z(y, zbar)


for _event in (event_x, event_z):
    _event.terminal = True
    _event.direction = 1.0


def simulate(t_end):
    """Run the event-triggered system on [0, t_end].

    Returns the event times of each layer (the transmission at t = 0 excluded) and
    the state at t_end.
    """
    y = model.initial_state()
    xbar = y[:model.N].copy()
    zbar = y[model.N:2 * model.N].copy()
    events_x, events_z = [], []
    t = 0.0
    while t < t_end:
        sol = solve_ivp(rhs, (t, t_end), y, method="DOP853", rtol=RTOL, atol=ATOL,
                        events=(event_x, event_z), args=(xbar, zbar))
        if sol.status != 1:  # reached t_end without an event
            if sol.status != 0:
                raise RuntimeError(sol.message)
            y = sol.y[:, -1]
            break
        # The terminal event that stopped the integration; with both roots in one
        # step solve_ivp stops at the earlier, so exactly one list is non-empty.
        fired = 0 if sol.t_events[0].size else 1
        t = float(sol.t_events[fired][-1])
        y = sol.y_events[fired][-1].copy()
        fire_x = fired == 0 or model.trigger_x(y, xbar) >= -model.tolerance_x(y)
        fire_z = fired == 1 or model.trigger_z(y, zbar) >= -model.tolerance_z(y)
        if fire_x:
            xbar = y[:model.N].copy()
            events_x.append(t)
        if fire_z:
            zbar = y[model.N:2 * model.N].copy()
            events_z.append(t)
    return events_x, events_z, y


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=3, help="timed runs (median reported)")
    parser.add_argument("--t-end", type=float, default=model.T_END, help="horizon")
    args = parser.parse_args()

    # One short untimed run first, as the Rust harness warms up before it times.
    simulate(min(1.0, args.t_end))
    times = []
    for _ in range(args.repeat):
        start = time.perf_counter()
        events_x, events_z, y_final = simulate(args.t_end)
        times.append(time.perf_counter() - start)
    model.report("scipy-dop853", times, args.repeat, events_x, events_z, y_final)


if __name__ == "__main__":
    main()
