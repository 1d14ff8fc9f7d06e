#!/usr/bin/env bash
# Create .venv (if missing) and install the project with the given extras, every
# package at the version constraints.txt locks (scripts/lock.sh regenerates it).
# Usage: bash scripts/setup.sh [extras]     e.g. bash scripts/setup.sh dev
set -euo pipefail
cd "$(dirname "$0")/.."
extras="${1:-}"
python_bin="${PYTHON:-python3}"
if [ ! -x .venv/bin/python ]; then
  "$python_bin" -m venv .venv
fi
.venv/bin/python -m pip install --quiet -c constraints.txt pip
spec="."
if [ -n "$extras" ]; then spec=".[$extras]"; fi
.venv/bin/python -m pip install --quiet -c constraints.txt -e "$spec"
