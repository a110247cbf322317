#!/usr/bin/env bash
# The main job: the 24m-3R boom at the paper's six orientations, rigid endpoint,
# deflected endpoint and deviation. Creates and reuses .venv.
set -euo pipefail
source "$(dirname "$0")/_venv.sh"
[ -f "$ROOT/.venv/.boomkit-installed-test" ] || _venv_ready ""
cd "$ROOT"
"$VENV/bin/boomkit" info urdf/boom_24m_3r.urdf
echo
"$VENV/bin/python" scripts/demo.py "$@"
