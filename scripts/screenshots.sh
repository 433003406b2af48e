#!/usr/bin/env bash
# Makes the screenshots of docs/VIEWING.md from the project's own outputs: Rerun's viewer
# on the MCAP recording of scenarios/paper-robots-attack.toml, drawn on the processor
# (no GPU, no display: Xvfb and Mesa's Vulkan on the CPU).
#
# Needs: xvfb-run (Debian: xvfb xauth), Mesa's Vulkan drivers (mesa-vulkan-drivers),
# Python 3 with venv. Installs rerun-sdk (the viewer) and Pillow in a venv of its own
# ($AUXLAYER_SHOTS_VENV, default target/shots-venv). Set AUXLAYER to a built binary to
# skip `cargo run`. Not part of the tests: the images change with the viewer's version.
set -euo pipefail
repo="$(cd "$(dirname "$0")/.." && pwd)"
cd "$repo"
for tool in xvfb-run python3; do
  command -v "$tool" > /dev/null || { echo "error: $tool not found (Debian: apt-get install xvfb xauth python3-venv)" >&2; exit 1; }
done
ls /usr/share/vulkan/icd.d/lvp_icd*.json > /dev/null 2>&1 \
  || { echo "error: Mesa's CPU Vulkan driver (lavapipe) not found (Debian: apt-get install mesa-vulkan-drivers)" >&2; exit 1; }
venv="${AUXLAYER_SHOTS_VENV:-$repo/target/shots-venv}"
if [ ! -x "$venv/bin/rerun" ]; then
  python3 -m venv "$venv"
  "$venv/bin/pip" install -q "rerun-sdk==0.47.0" pillow
fi
# Rerun shows the file's path: a short one.
out="${TMPDIR:-/tmp}/auxlayer-shots"
mkdir -p "$out"
if [ -n "${AUXLAYER:-}" ]; then run=("$AUXLAYER"); else run=(cargo run --release -q --); fi
"${run[@]}" run scenarios/paper-robots-attack.toml --mcap "$out/robots.mcap" --no-plots --out "$out/robots"
rm -f "$out/rerun.png"
WGPU_BACKEND=vulkan xvfb-run -a -s "-screen 0 1600x900x24" \
  "$venv/bin/rerun" "$out/robots.mcap" --window-size 1600x900 --screenshot-to "$out/rerun.png" \
  > "$out/rerun.log" 2>&1 || { echo "error: rerun failed, see $out/rerun.log" >&2; exit 1; }
"$venv/bin/python" - "$out/rerun.png" "$repo/docs/img/rerun-robots.png" <<'PY'
import sys
from PIL import Image
im = Image.open(sys.argv[1]).convert("RGB")
im = im.resize((1600, 900), Image.LANCZOS)
im.save(sys.argv[2], optimize=True)
print("wrote", sys.argv[2])
PY
