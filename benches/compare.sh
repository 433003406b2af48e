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

# The Rust harness runs three times, before SciPy, between and after NumPy, and the
# median is compared: this machine's speed drifts by tens of percent within minutes.
rust_run() {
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
rust_1="$(rust_run)"

echo "SciPy DOP853 baseline..." >&2
scipy_json="$(pyrun "$py_dir/scipy_baseline.py")"
rust_2="$(rust_run)"

echo "NumPy forward Euler baseline..." >&2
euler_json="$(pyrun "$py_dir/numpy_euler.py" --t-end "$euler_t_end")"
rust_3="$(rust_run)"

pyrun "$py_dir/report.py" --rust "$rust_1" --rust "$rust_2" --rust "$rust_3" \
    --scipy "$scipy_json" --euler "$euler_json" --euler-t-end "$euler_t_end" \
    --out "$root/benches/results.md"
