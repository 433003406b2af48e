#!/usr/bin/env bash
# Creates the Python environment of the wire-format test: a venv with eclipse-zenoh
# from PyPI (the decoder itself uses only the standard library besides zenoh).
# Usage: crates/auxlayer-net/tests/python/setup-venv.sh [VENV_DIR]   (default: target/py-zenoh)
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
venv="${1:-$here/../../../../target/py-zenoh}"
python3 -m venv "$venv"
"$venv/bin/pip" install --quiet --upgrade pip
"$venv/bin/pip" install --quiet "eclipse-zenoh>=1.0,<2"
"$venv/bin/python" -c "import zenoh; print('eclipse-zenoh', zenoh.__version__ if hasattr(zenoh, '__version__') else '')"
