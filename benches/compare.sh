#!/usr/bin/env bash
# Times the Rust simulator against the Python baselines on the paper's example and
# prints a table (also written to benches/results.md).
#
# Usage: benches/compare.sh
#        QUICK=1 benches/compare.sh   # NumPy Euler to t_end = 2, its time scaled by 10
set -euo pipefail

root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
py_dir="$root/benches/python"

"$py_dir/setup.sh"
py="$py_dir/.venv/bin/python"

# These OpenBLAS settings are present on some machines and slow NumPy down.
pyrun() {
    env -u OPENBLAS_CORETYPE -u OPENBLAS_L2_SIZE "$py" "$@"
}

euler_t_end=20
if [ "${QUICK:-0}" = "1" ]; then
    euler_t_end=2
    echo "QUICK=1: the NumPy Euler baseline runs to t_end = 2 and its time is scaled by 10." >&2
fi

# Two sides measured minutes apart see different machines: this one's speed drifts by
# tens of percent within minutes (both baselines and the harness alike). So the adaptive
# comparison is paired: ROUNDS (default 5) rounds of one Rust harness run and one SciPy
# run back to back, the ratio taken within each round and the median ratio reported.
# Every measurement starts after a pause (SETTLE_S seconds, default 3): in the seconds
# right after the 30-second NumPy run the adaptive harness (then 51 runs, 75 ms) ran
# 2.05 ms where it ran 1.46-1.49 ms before it and 5 s after it (BENCHMARKS.md). Each
# harness run times a window of at least 1.5 s, as long as one SciPy run.
settle() {
    sleep "${SETTLE_S:-3}"
}
rust_run() {
    settle
    echo "Rust harness (cargo bench -p auxlayer --bench paper_timing)..." >&2
    # Cargo may print other lines on stdout; the harness's result is the last JSON line.
    local line
    line="$(cd "$root" && cargo bench -p auxlayer --bench paper_timing -- --json \
        | grep '^{' | tail -n 1 || true)"
    if [ -z "$line" ]; then
        echo "error: the Rust harness printed no JSON line" >&2
        exit 1
    fi
    echo "$line"
}
# Built first, so that no measurement follows a compilation.
(cd "$root" && cargo bench -p auxlayer --bench paper_timing --no-run >&2)

report_args=()
for k in $(seq "${ROUNDS:-5}"); do
    report_args+=(--rust "$(rust_run)")
    settle
    echo "SciPy DOP853 baseline (round $k)..." >&2
    report_args+=(--scipy "$(pyrun "$py_dir/scipy_baseline.py" --repeat 1)")
done

settle
echo "NumPy forward Euler baseline..." >&2
euler_json="$(pyrun "$py_dir/numpy_euler.py" --t-end "$euler_t_end")"
# Two seconds more than the usual pause: the harness was back to its speed 5 s after NumPy.
sleep 2
report_args+=(--rust "$(rust_run)")

pyrun "$py_dir/report.py" "${report_args[@]}" \
    --euler "$euler_json" --euler-t-end "$euler_t_end" \
    --settle "${SETTLE_S:-3}" --out "$root/benches/results.md"
