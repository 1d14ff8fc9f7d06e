#!/usr/bin/env bash
# Quick start, command 1: set up .venv and rebuild the whole pipeline on params.yaml.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
export DVC_NO_ANALYTICS=1
# shellcheck disable=SC1091
source .venv/bin/activate
dvc repro "$@"
dvc status
