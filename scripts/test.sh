#!/usr/bin/env bash
# Lint and run the whole test suite in .venv (created and reused). Extra arguments go to pytest.
set -euo pipefail
source "$(dirname "$0")/_venv.sh"
_venv_ready test
cd "$ROOT"
"$VENV/bin/ruff" check boomkit tests scripts
"$VENV/bin/ruff" format --check boomkit tests scripts
"$VENV/bin/mypy" boomkit
"$VENV/bin/python" -m pytest "$@"
