"""Builds the comparison table of the Rust simulator against the Python baselines.

Pairs the Rust adaptive integrator with SciPy's DOP853 and the Rust forward Euler
with the NumPy one. Prints a Markdown table and writes it to --out.

The k-th --scipy line is paired with the k-th --rust line (run back to back): the
adaptive ratio is the median of the ratios within those pairs. The Euler ratio is the
NumPy time over the median of all Rust runs.
"""

import argparse
import statistics
import json

from model import T_END


def percent_diff(python, rust):
    """Relative difference of the Python count from the Rust count, in percent."""
    if rust == 0:
        return "n/a" if python else "0.00 %"
    return f"{100.0 * (python - rust) / rust:+.2f} %"


def row(cells):
    return "| " + " | ".join(str(c) for c in cells) + " |"


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--rust", required=True, action="append",
                        help="JSON line of the Rust harness (repeat it: the median of the "
                             "runs is compared)")
    parser.add_argument("--scipy", required=True, action="append",
                        help="JSON line of scipy_baseline.py (repeat it: the k-th is "
                             "paired with the k-th --rust line)")
    parser.add_argument("--euler", required=True, help="JSON line of numpy_euler.py")
    parser.add_argument("--euler-t-end", type=float, default=T_END,
                        help="horizon the NumPy Euler baseline ran to; a shorter one "
                             "has its time scaled up to the full horizon")
    parser.add_argument("--out", required=True, help="Markdown file to write")
    parser.add_argument("--settle", type=float, default=0.0,
                        help="pause before every measurement, seconds (for the notes)")
    args = parser.parse_args()

    runs = [json.loads(r) for r in args.rust]
    for m in ("adaptive", "euler"):
        counts = {(r[m]["physical_events"], r[m]["auxiliary_events"]) for r in runs}
        if len(counts) != 1:
            raise SystemExit(f"error: the Rust runs disagree on the {m} event counts: {counts}")
    rust = {m: dict(runs[0][m], seconds=statistics.median(r[m]["seconds"] for r in runs))
            for m in ("adaptive", "euler")}
    scipy_runs = [json.loads(r) for r in args.scipy]
    if len(scipy_runs) > len(runs):
        raise SystemExit(f"error: {len(scipy_runs)} SciPy runs but only {len(runs)} Rust runs "
                         "to pair them with")
    counts = {(r["physical_events"], r["auxiliary_events"]) for r in scipy_runs}
    if len(counts) != 1:
        raise SystemExit(f"error: the SciPy runs disagree on the event counts: {counts}")
    scipy = dict(scipy_runs[0], seconds=statistics.median(r["seconds"] for r in scipy_runs),
                 repeats=sum(r["repeats"] for r in scipy_runs))
    paired = [s["seconds"] / r["adaptive"]["seconds"] for s, r in zip(scipy_runs, runs)]
    adaptive_ratio = statistics.median(paired)
    # The adaptive row shows the median of the Rust runs that were paired with SciPy's.
    rust["adaptive"]["seconds"] = statistics.median(
        r["adaptive"]["seconds"] for r in runs[:len(scipy_runs)])
    euler = json.loads(args.euler)
    scale = T_END / args.euler_t_end
    scaled = scale != 1.0
    euler_seconds = euler["seconds"] * scale

    header = ["method", "seconds", "physical events", "auxiliary events",
              "time python/rust", "physical events vs rust", "auxiliary events vs rust"]
    lines = [row(header), row(["---"] * len(header))]
    lines.append(row(["rust adaptive", f"{rust['adaptive']['seconds']:.4f}",
                      rust["adaptive"]["physical_events"],
                      rust["adaptive"]["auxiliary_events"], "", "", ""]))
    lines.append(row(["scipy-dop853", f"{scipy['seconds']:.4f}",
                      scipy["physical_events"], scipy["auxiliary_events"],
                      f"{adaptive_ratio:.1f}x",
                      percent_diff(scipy["physical_events"],
                                   rust["adaptive"]["physical_events"]),
                      percent_diff(scipy["auxiliary_events"],
                                   rust["adaptive"]["auxiliary_events"])]))
    lines.append(row(["rust euler", f"{rust['euler']['seconds']:.4f}",
                      rust["euler"]["physical_events"],
                      rust["euler"]["auxiliary_events"], "", "", ""]))
    # A shortened Euler run covers only part of the horizon: its counts are not comparable.
    lines.append(row(["numpy-euler" + (" (scaled)" if scaled else ""),
                      f"{euler_seconds:.4f}",
                      euler["physical_events"], euler["auxiliary_events"],
                      f"{euler_seconds / rust['euler']['seconds']:.1f}x",
                      "n/a" if scaled else percent_diff(euler["physical_events"],
                                                        rust["euler"]["physical_events"]),
                      "n/a" if scaled else percent_diff(euler["auxiliary_events"],
                                                        rust["euler"]["auxiliary_events"])]))

    notes = [
        f"Paper example, beta = 1, t_end = {T_END:g}; SciPy: DOP853, rtol 1e-10, atol 1e-12; "
        "Euler: dt = 1e-5. Python times are the median of "
        f"{scipy['repeats']} (SciPy) and {euler['repeats']} (NumPy) runs.",
    ]
    notes.append(
        f"SciPy against Rust adaptive: the median of {len(paired)} paired rounds (one Rust "
        "harness run, then one SciPy run, the ratio taken within the round; the seconds "
        "columns are the medians of those runs): "
        + ", ".join(f"{s['seconds']:.3f} s / {r['adaptive']['seconds'] * 1e3:.2f} ms = {p:.0f}x"
                    for s, r, p in zip(scipy_runs, runs, paired)) + ".")
    if len(runs) > 1:
        notes.append(
            f"Rust times are the median of {len(runs)} harness runs spread over the "
            "measurement (one a round, and one after NumPy), each the mean over a window of "
            "at least 1.5 s of back-to-back simulations: adaptive "
            + ", ".join(f"{r['adaptive']['seconds'] * 1e3:.2f}" for r in runs)
            + " ms; Euler "
            + ", ".join(f"{r['euler']['seconds'] * 1e3:.1f}" for r in runs) + " ms.")
    if args.settle > 0:
        notes.append(f"Every measurement started after a pause of {args.settle:g} s.")
    if scaled:
        notes.append(
            f"QUICK: numpy-euler ran to t_end = {args.euler_t_end:g} and its time is "
            f"scaled by {scale:g}; its event counts cover [0, {args.euler_t_end:g}] only "
            "and are not compared.")
    text = "\n".join(["# Rust simulator vs Python baselines", ""] + lines + [""] + notes) + "\n"
    print(text, end="")
    with open(args.out, "w", encoding="utf-8") as out:
        out.write(text)


if __name__ == "__main__":
    main()
