"""A lean core: what the core commands need is installed by ``pip install boomkit``."""

from __future__ import annotations

import subprocess
import sys

import pytest
from conftest import BOOM_URDF

from boomkit.cli import main
from boomkit.extras import EXTRAS

BOOM = str(BOOM_URDF)

#: Runs boomkit's main with every optional dependency made unimportable.
WITHOUT_EXTRAS = """
import sys
for name in {modules!r}:
    sys.modules[name] = None  # an import of it raises ImportError
from boomkit.cli import main
sys.exit(main({argv!r}))
"""


def _without_extras(argv, cwd):
    code = WITHOUT_EXTRAS.format(modules=sorted(EXTRAS), argv=list(argv))
    return subprocess.run(
        [sys.executable, "-c", code], cwd=cwd, capture_output=True, text=True, timeout=120
    )


@pytest.mark.parametrize(
    "argv",
    [
        ["info", BOOM],
        ["pose", BOOM, "--q", "0", "5", "-5", "35"],
        ["reach", BOOM, "--target", "15", "2", "8"],
        ["sensors", BOOM, "--q", "0", "5", "-5", "35"],
        ["study", BOOM, "--grid", "paper", "-o", "grid.csv"],
    ],
)
def test_core_commands_run_without_any_extra(tmp_path, argv):
    """info, pose, reach, sensors and a CSV study need no optional dependency."""
    done = _without_extras(argv, tmp_path)
    assert done.returncode == 0, done.stderr


@pytest.mark.parametrize(
    ("argv", "extra"),
    [
        (["view", BOOM, "--q", "0", "5", "-5", "35", "--no-browser"], "viewer"),
        (["study", BOOM, "--grid", "paper", "-o", "g.csv", "--plots", "figs"], "plots"),
        (["study", BOOM, "--grid", "paper", "-o", "g.parquet"], "parquet"),
        (["study", BOOM, "--grid", "paper", "-o", "g.csv", "--scheduler", "tcp://x:1"], "dask"),
    ],
)
def test_a_missing_extra_is_named_in_one_line(tmp_path, argv, extra):
    """A command that needs an extra that is missing says which, in one line, status 2."""
    done = _without_extras(argv, tmp_path)
    assert done.returncode == 2
    assert f"pip install 'boomkit[{extra}]'" in done.stderr
    assert len(done.stderr.strip().splitlines()) == 1
    assert not list(tmp_path.iterdir())  # nothing written


def test_version(capsys):
    """``boomkit --version`` prints the installed version."""
    import importlib.metadata

    with pytest.raises(SystemExit) as info:
        main(["--version"])
    assert info.value.code == 0
    assert capsys.readouterr().out.strip() == f"boomkit {importlib.metadata.version('boomkit')}"
