#!/usr/bin/env bash
# W-MSR against the undefended run on the same graph, in the same session: the goal is
# W-MSR within 3 times of `kind = "none"` at 10^5 agents (random geometric graph, mean
# degree about 20, forward Euler dt = 1e-3, T = 10). Each round runs both protocols back
# to back, in alternating order, and the ratio is taken within the round (this machine's
# speed drifts by tens of percent within minutes).
#
# Usage: benches/protocols.sh            # rgg-1e5, T = 10, 2 rounds
#        SCENARIO=scenarios/bench/rgg-1e4.toml T_END=1 ROUNDS=3 benches/protocols.sh
set -euo pipefail

root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
scenario="${SCENARIO:-$root/scenarios/bench/rgg-1e5.toml}"
t_end="${T_END:-10.0}"
rounds="${ROUNDS:-2}"
bin="$root/target/release/auxlayer"
[ -x "$bin" ] || (cd "$root" && cargo build --release --quiet)
out="$(mktemp -d)"
trap 'rm -rf "$out"' EXIT

run() { # protocol -> "wall solve"
    local k="$1" start end
    start=$(date +%s.%N)
    "$bin" run "$scenario" --no-plots --out "$out/$k" --set "protocol.kind=\"$k\"" \
        --set "t_end=$t_end" --set 'output.agents=[1,2,3]' --json > "$out/$k.json" 2>/dev/null
    end=$(date +%s.%N)
    python3 - "$out/$k.json" "$start" "$end" <<'PY'
import json, sys
s = json.load(open(sys.argv[1]))
print(f"{float(sys.argv[3]) - float(sys.argv[2]):.2f} {s['stats']['solve_s']:.2f}")
PY
}

echo "| round | none wall (solve) | w-msr wall (solve) | ratio wall | ratio solve |"
echo "|---|---|---|---|---|"
for r in $(seq "$rounds"); do
    if [ $((r % 2)) -eq 1 ]; then
        read -r nw ns <<<"$(run none)"; read -r ww ws <<<"$(run w-msr)"
    else
        read -r ww ws <<<"$(run w-msr)"; read -r nw ns <<<"$(run none)"
    fi
    python3 -c "print(f'| $r | $nw s ($ns s) | $ww s ($ws s) | {$ww/$nw:.2f} | {$ws/$ns:.2f} |')"
done
