#!/usr/bin/env bash
# The Python package's tests: creates a virtual environment (python/.venv, or
# $AUXLAYER_VENV), installs the package from this clone (`pip install ./python`: maturin
# builds crates/auxlayer-py in release) and the test requirements from PyPI, builds the
# CLI the tests compare with, and runs pytest. Extra arguments go to pytest.
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
repo="$(dirname "$here")"
venv="${AUXLAYER_VENV:-$here/.venv}"
python="${PYTHON:-python3}"

if [ ! -x "$venv/bin/python" ]; then
  "$python" -m venv "$venv"
fi
py="$venv/bin/python"
export PIP_DISABLE_PIP_VERSION_CHECK=1
"$py" -m pip install -q pytest numpy pandas "dask[distributed]" matplotlib mcap mcap-ros2-support rosbags websockets "eclipse-zenoh~=1.10"
"$py" -m pip install -q "$here"

# The tests compare with the command line built from the same workspace.
(cd "$repo" && cargo build -q --release -p auxlayer-cli)
export AUXLAYER_CLI="$repo/target/release/auxlayer"

cd "$here"
# `pytest`, not `python -m pytest`: the source folder python/auxlayer (no extension
# in it) must not shadow the installed package.
exec "$venv/bin/pytest" -q -p no:cacheprovider tests "$@"
