# Sourced by demo.sh and test.sh: create .venv with Python ≥ 3.11 if needed and
# (re)install boomkit into it when pyproject.toml, setup.py or the compiled kernels changed. Usage: _venv_ready EXTRAS ("" for none)
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
VENV="$ROOT/.venv"

_find_python() {
    for candidate in "${PYTHON:-}" python3 python3.13 python3.12 python3.11 python; do
        [ -n "$candidate" ] || continue
        if command -v "$candidate" >/dev/null 2>&1 &&
            "$candidate" -c 'import sys; sys.exit(sys.version_info < (3, 11))' 2>/dev/null; then
            echo "$candidate"
            return 0
        fi
    done
    echo "boomkit needs Python >= 3.11 with venv and pip; set PYTHON=/path/to/python3.11" >&2
    return 1
}

_venv_ready() {
    local extras="$1"
    if [ ! -x "$VENV/bin/python" ]; then
        local py
        py="$(_find_python)"
        echo "creating $VENV with $py" >&2
        "$py" -m venv "$VENV"
    fi
    local stamp="$VENV/.boomkit-installed-${extras:-core}"
    local want
    # What the install builds from: the project's metadata and the compiled kernels.
    want="$(cat "$ROOT/pyproject.toml" "$ROOT/setup.py" "$ROOT"/boomkit/_*.c "$ROOT"/boomkit/_*.h | sha256sum | cut -d' ' -f1)"
    if [ ! -f "$stamp" ] || [ "$(cat "$stamp")" != "$want" ]; then
        echo "installing boomkit[$extras] into $VENV" >&2
        "$VENV/bin/python" -m pip install --quiet --upgrade pip
        if [ -n "$extras" ]; then
            "$VENV/bin/python" -m pip install --quiet -e "$ROOT[$extras]"
        else
            "$VENV/bin/python" -m pip install --quiet -e "$ROOT"
        fi
        echo "$want" >"$stamp"
    fi
}
