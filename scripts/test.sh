#!/usr/bin/env bash
# Quick start, command 2: set up .venv with the dev tools and the dask extra, lint, and
# run the tests (the process-pool and Dask executors are tested against each other).
# Extra arguments go to pytest, e.g. `bash scripts/test.sh -m "not pipeline"`.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh dev,dask
export DVC_NO_ANALYTICS=1
# shellcheck disable=SC1091
source .venv/bin/activate
ruff check .
# two workers, whole files each, in the order tests/conftest.py sets: the DVC pipeline
# (one core: its params say workers 1) builds on one worker while the other runs the
# rest of the suite, and the DVC experiments tests copy that build at the end
python -m pytest -n 2 --dist loadfile --no-loadscope-reorder "$@"
