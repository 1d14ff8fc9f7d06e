#!/usr/bin/env bash
# Regenerate constraints.txt, the lock of the whole dependency tree: install the
# project with every extra into a fresh virtual environment (taking the newest
# versions pyproject.toml allows) and freeze it. Run after changing dependencies;
# scripts/setup.sh (both README commands and CI) installs with `-c constraints.txt`.
set -euo pipefail
cd "$(dirname "$0")/.."
python_bin="${PYTHON:-python3}"
tmp="$(mktemp -d)"
trap 'rm -rf "$tmp"' EXIT
"$python_bin" -m venv "$tmp/venv"
"$tmp/venv/bin/python" -m pip install --quiet --upgrade pip
"$tmp/venv/bin/python" -m pip install --quiet ".[dev,dask]"
{
  echo "# The lock of the whole dependency tree (pip constraints), written by scripts/lock.sh"
  echo "# on $("$tmp/venv/bin/python" --version) $(uname -m). Installs use it: pip install -c constraints.txt ..."
  "$tmp/venv/bin/python" -m pip freeze --all --exclude peginhole | sed 's/^torch==\([0-9.]*\)+cpu$/torch==\1/' | LC_ALL=C sort -f
} > constraints.txt
echo "wrote constraints.txt ($(grep -vc '^#' constraints.txt) packages)"
