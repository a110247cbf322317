#!/usr/bin/env bash
# Build the manual into site/ (not committed): run the examples and the manual's commands
# (their output goes to docs/_generated/, which the pages include), then
# `mkdocs build --strict`, which fails on a broken link, a missing include or a page
# left out of the nav. Creates and reuses .venv with the docs extra. Works offline.
set -euo pipefail
source "$(dirname "$0")/_venv.sh"
_venv_ready docs
cd "$ROOT"
start=$SECONDS
"$VENV/bin/python" scripts/docs_outputs.py
# Material prints a banner about its successor on every build; the build is the same.
NO_MKDOCS_2_WARNING=1 "$VENV/bin/python" -m mkdocs build --strict --quiet --site-dir site
echo "docs: built site/index.html in $((SECONDS - start)) s"
