"""What the ``boomkit pose`` process loads: only what it uses (no timing, sys.modules).

The whole process's time is judged in scripts/bench.py (issue 20: at most twice
``python -c "import numpy, pinocchio"``); here, deterministically, that the command and
``import boomkit`` do not load the optional heavy modules nor the other subcommands, and
that the parser built for one subcommand says what the whole one says.
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys

import pytest
from conftest import BOOM_URDF, ROOT

import boomkit
import boomkit.cli
from boomkit.cli import SUMMARIES, get_argument_parser

#: Modules the pose command has no use for: optional extras and the parts of boomkit
#: (and of the standard library) that only other commands or methods need.
UNUSED = (
    "pandas", "pyarrow", "dask", "distributed", "matplotlib", "meshcat", "hypothesis",
    "scipy", "numba", "tqdm", "yourdfpy", "trimesh", "PyNite", "openseespy",
    "boomkit.calibration", "boomkit.study", "boomkit.parquet", "boomkit.rows",
    "boomkit.cluster", "boomkit.pipeline", "boomkit.targets", "boomkit.sweep",
    "boomkit.generator", "boomkit.viewer", "boomkit.scene", "boomkit.plots",
    "boomkit.meshcat_server", "boomkit.snapshot", "boomkit.info", "boomkit.worst",
    "boomkit.sensors",
    *(f"boomkit.cli.{name.replace('-', '_')}" for name in SUMMARIES if name != "pose"),
    "socket", "tempfile", "tomllib", "numpy.ma", "importlib.metadata",
)  # fmt: skip

#: Run in a fresh interpreter: the command as a user types it, then the modules loaded.
_POSE = """
import contextlib, io, json, sys
from boomkit.cli import main
with contextlib.redirect_stdout(io.StringIO()):
    code = main(sys.argv[1:])
print(json.dumps({"code": code, "modules": sorted(sys.modules)}))
"""


#: The modules loaded, as the last line of what the code printed.
_MODULES = "print(json.dumps({'modules': sorted(sys.modules)}))"


def _loaded(code: str, *argv: str) -> dict:
    out = subprocess.run(
        [sys.executable, "-c", code, *argv], capture_output=True, text=True, check=True, cwd=ROOT
    )
    result: dict = json.loads(out.stdout.splitlines()[-1])
    return result


@pytest.fixture(scope="module")
def unused() -> set[str]:
    """:data:`UNUSED` less what ``import numpy, pinocchio`` loads here (not boomkit's doing)."""
    anchor = _loaded(f"import json, sys, numpy, pinocchio; {_MODULES}")["modules"]
    return set(UNUSED) - set(anchor)


def test_the_pose_command_loads_only_what_it_uses(unused):
    """`boomkit pose` runs without the extras, the other subcommands or the study's pipeline."""
    result = _loaded(_POSE, "pose", str(BOOM_URDF), "--q", "0", "5", "-5", "35")
    assert result["code"] == 0
    modules = set(result["modules"])
    assert {"numpy", "pinocchio", "boomkit.cli.pose"} <= modules  # the check checks
    assert sorted(modules & unused) == []


def test_import_boomkit_loads_none_of_its_modules(unused):
    """`import boomkit` (and listing its names) loads no boomkit module, no extra, no numpy."""
    modules = set(_loaded(f"import json, sys, boomkit; dir(boomkit); {_MODULES}")["modules"])
    assert "boomkit" in modules
    assert sorted(m for m in modules if m.startswith("boomkit.")) == []
    assert sorted(modules & {"numpy", "pinocchio", *unused}) == []


def _choices(parser: argparse.ArgumentParser) -> dict[str, argparse.ArgumentParser]:
    (sub,) = [a for a in parser._actions if isinstance(a, argparse._SubParsersAction)]
    return dict(sub.choices)


def test_the_summaries_are_the_subcommands():
    """SUMMARIES names every command module, in the order --help lists them."""
    full = _choices(get_argument_parser())
    assert list(full) == list(SUMMARIES)
    assert [m.NAME for m in boomkit.cli.COMMANDS] == list(SUMMARIES)
    assert set(boomkit.cli.EXAMPLES) == set(SUMMARIES)


@pytest.mark.parametrize("only", ["", *SUMMARIES])
def test_a_parser_built_for_one_subcommand_says_what_the_whole_one_says(only):
    """`boomkit --help` and the chosen subcommand's --help are the same either way."""
    full = get_argument_parser()
    lazy = get_argument_parser(only)
    assert lazy.format_help() == full.format_help()
    assert lazy.format_usage() == full.format_usage()
    if only:
        assert _choices(lazy)[only].format_help() == _choices(full)[only].format_help()


def test_python_m_boomkit_runs_the_command():
    """`python -m boomkit` is the `boomkit` command (its output, its exit status)."""
    argv = ["pose", str(BOOM_URDF), "--q", "0", "5", "-5", "35"]
    via_m = subprocess.run(
        [sys.executable, "-m", "boomkit", *argv], capture_output=True, text=True, cwd=ROOT
    )
    wrong = subprocess.run(
        [sys.executable, "-m", "boomkit", "pose"], capture_output=True, text=True, cwd=ROOT
    )
    assert via_m.returncode == 0 and via_m.stderr == ""
    assert "deflected endpoint" in via_m.stdout and "residual" in via_m.stdout
    assert wrong.returncode == 2 and wrong.stderr.startswith("boomkit pose: error: ")
    assert boomkit.__name__ == "boomkit"
