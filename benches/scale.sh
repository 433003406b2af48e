#!/usr/bin/env bash
# Scaling of the per-agent (distributed) trigger: random geometric graphs (mean degree
# about 20; numbered as drawn, and numbered cell by cell with `numbering = "cells"`) and
# rings, N = 10^3, 10^4, 10^5, T = 10 s, Euler dt = 1e-3 and adaptive;
# wall time, events and peak memory of `auxlayer run`, the solve time alone
# (stats.solve_s), the bare sparse product of the same matrix (the floor), and the
# scipy.sparse peer at N = 10^4. Writes benches/scale.json and benches/scale.png.
#
# Usage: benches/scale.sh            (ADAPTIVE_MAX=10000 caps the adaptive runs)
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$root"
cargo build --release -q -p auxlayer-cli
cargo build --release -q -p auxlayer --example csr_floor
"$root/benches/python/setup.sh"
py="$root/benches/python/.venv/bin/python"
bin="$root/target/release/auxlayer"
out="$root/benches/scale.json"
tmp="$(mktemp -d)"
adaptive_max="${ADAPTIVE_MAX:-10000}"
echo "[" > "$out"
first=1
record() {
    if [ $first -eq 0 ]; then echo "," >> "$out"; fi
    first=0
    echo "$1" >> "$out"
}
for graph in rgg rgg-cells ring; do
    for n in 1e3 1e4 1e5; do
        sc="scenarios/bench/$graph-$n.toml"
        if [ "$graph" = rgg-cells ]; then
            # The same random geometric graphs, agents numbered cell by cell (locality).
            sc="$tmp/rgg-cells-$n.toml"
            sed 's/seed = 1 }/seed = 1, numbering = "cells" }/' "scenarios/bench/rgg-$n.toml" > "$sc"
            grep -q 'numbering = "cells"' "$sc"
        fi
        agents=$(python3 -c "print(int(float('$n')))")
        for method in euler adaptive; do
            if [ "$method" = adaptive ] && [ "$agents" -gt "$adaptive_max" ]; then continue; fi
            set_args=()
            if [ "$method" = adaptive ]; then
                set_args=(--set 'solver.method="adaptive"' --set solver.rtol=1e-6 --set solver.atol=1e-9)
            fi
            echo "$graph N=$agents $method ..." >&2
            /usr/bin/time -f "%e %M" -o "$tmp/time" "$bin" run "$sc" "${set_args[@]}" --out "$tmp/run" --no-plots --json > "$tmp/summary.json" 2> "$tmp/err" || true
            read -r wall kb < "$tmp/time"
            floor=$("$root/target/release/examples/csr_floor" "$sc")
            record "$(python3 - "$tmp/summary.json" "$graph" "$agents" "$method" "$wall" "$kb" "$floor" <<'PY'
import json, sys
s = json.load(open(sys.argv[1]))
floor = json.loads(sys.argv[7])
steps = s["stats"]["steps"]
print(json.dumps({
    "graph": sys.argv[2], "agents": int(sys.argv[3]), "method": sys.argv[4],
    "wall_s": float(sys.argv[5]), "peak_mb": int(sys.argv[6]) / 1024,
    "solve_s": s["stats"]["solve_s"], "steps": steps,
    "events_physical": s["events"]["physical"]["count"],
    "events_auxiliary": s["events"]["auxiliary"]["count"],
    "termination": s["termination"]["kind"],
    "per_agent_second_us": 1e6 * s["stats"]["solve_s"] / (int(sys.argv[3]) * s["t_final"]) if s["t_final"] > 0 else None,
    "product_s": floor["product_s"], "nnz": floor["nnz"],
    "step_over_product": s["stats"]["solve_s"] / steps / floor["product_s"] if steps else None,
    "pair_s": floor["pair_s"],
    "step_over_pair": s["stats"]["solve_s"] / steps / floor["pair_s"] if steps else None,
}))
PY
)"
        done
    done
done
# The peer and our run alternately, three times each: this machine's speed drifts by
# tens of percent from minute to minute, so compare neighbours in time.
for rep in 1 2 3; do
    echo "scipy.sparse peer and ours, rgg N=1e4, round $rep ..." >&2
    peer=$(env -u OPENBLAS_CORETYPE -u OPENBLAS_L2_SIZE "$py" benches/python/scipy_sparse_euler.py scenarios/bench/rgg-1e4.toml | grep '^{' | tail -n 1)
    record "{\"peer\": \"scipy.sparse\", \"graph\": \"rgg\", \"agents\": 10000, \"round\": $rep, \"result\": $peer}"
    ours=$("$bin" run scenarios/bench/rgg-1e4.toml --out "$tmp/run" --no-plots --json | python3 -c 'import json,sys; s=json.load(sys.stdin); print(json.dumps({"solve_s": s["stats"]["solve_s"], "events_physical": s["events"]["physical"]["count"], "events_auxiliary": s["events"]["auxiliary"]["count"]}))')
    record "{\"ours\": \"auxlayer\", \"graph\": \"rgg\", \"agents\": 10000, \"round\": $rep, \"result\": $ours}"
done
echo "scipy.sparse peer, rgg N=1e4, numbered by cells ..." >&2
peer=$(env -u OPENBLAS_CORETYPE -u OPENBLAS_L2_SIZE "$py" benches/python/scipy_sparse_euler.py "$tmp/rgg-cells-1e4.toml" | grep '^{' | tail -n 1)
record "{\"peer\": \"scipy.sparse\", \"graph\": \"rgg-cells\", \"agents\": 10000, \"result\": $peer}"
echo "]" >> "$out"
"$py" benches/python/scale_plot.py "$out" "$root/benches/scale.png"
echo "wrote $out and benches/scale.png" >&2
