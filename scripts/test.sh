#!/usr/bin/env bash
# Every test of the project, Rust and Python, in one command:
#   bash scripts/test.sh
# 1. the Python environment of the wire-format test (eclipse-zenoh in target/py-zenoh);
# 2. the Rust workspace (`cargo test --workspace --release`), with every check that needs
#    an outside program made mandatory: a missing Chromium or eclipse-zenoh is a failure,
#    not a skip (AUXLAYER_REQUIRE_BROWSER, AUXLAYER_REQUIRE_PYTHON);
# 3. the Python package (python/ci.sh: pip install ./python into a venv, then pytest).
# Cargo's --no-fail-fast runs every test binary even when one fails, so one failure does
# not hide the others; the script's exit status is non-zero if any step failed.
# Set AUXLAYER_REQUIRE_BROWSER=0 to let the report test skip where Chromium cannot be
# installed (it then says so).
set -uo pipefail
cd "$(dirname "$0")/.."

status=0
step() {
  echo "==> $*" >&2
  "$@" || { echo "FAILED: $*" >&2; status=1; }
}

if [ ! -x target/py-zenoh/bin/python ]; then
  step crates/auxlayer-net/tests/python/setup-venv.sh
fi
export AUXLAYER_REQUIRE_BROWSER="${AUXLAYER_REQUIRE_BROWSER:-1}"
export AUXLAYER_REQUIRE_PYTHON=1
step cargo test --workspace --release --no-fail-fast
step bash python/ci.sh
if [ "$status" -ne 0 ]; then
  echo "some tests failed (see FAILED above)" >&2
fi
exit "$status"
