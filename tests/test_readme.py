"""The README is a short front door whose code runs, whose commands exist and whose links hold.

Python blocks run as written (blocks marked ``{.python .notest}`` are skipped); the demo's
output it shows is the demo's; every relative link names a file of the checkout.
"""

from __future__ import annotations

import contextlib
import io
import os
import re
import runpy
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
README = (ROOT / "README.md").read_text(encoding="utf-8")
_BLOCK = re.compile(r"^```python\n(.*?)^```$", re.MULTILINE | re.DOTALL)


def _blocks() -> list[tuple[int, str]]:
    return [(README.count("\n", 0, m.start()) + 1, m.group(1)) for m in _BLOCK.finditer(README)]


def test_the_readme_is_short():
    """A front door of about 10 KB: the rest is in the manual."""
    assert len(README.encode("utf-8")) <= 10 * 1024


def test_the_readme_has_a_python_example():
    """The README shows the Python API in a runnable block."""
    assert len(_blocks()) >= 1


@pytest.mark.parametrize(
    ("line", "code"), [pytest.param(line, code, id=f"line{line}") for line, code in _blocks()]
)
def test_readme_python_block_runs(line, code, monkeypatch, capsys):
    """One Python block of the README runs from the repository's root.

    A ``print(...)  # TEXT`` line says what it prints: TEXT is in the output.
    """
    monkeypatch.chdir(ROOT)
    exec(compile(code, f"README.md:{line}", "exec"), {"__name__": "readme"})
    out = capsys.readouterr().out
    for said in re.findall(r"^print\(.*\)  # (.+)$", code, re.MULTILINE):
        assert said in out, (said, out)


@pytest.mark.parametrize("command", ["scripts/demo.sh", "scripts/test.sh", "scripts/docs.sh"])
def test_the_readme_commands_exist(command):
    """The commands the README gives are executable scripts of the checkout."""
    assert command in README
    path = ROOT / command
    assert path.is_file() and os.access(path, os.X_OK), command


def test_the_demo_prints_what_the_readme_shows(monkeypatch):
    """The demo's table in the README is the one the demo prints, line for line."""
    shown = README.split("The demo prints:", 1)[1].split("```\n", 2)[1].splitlines()
    assert len(shown) >= 7
    monkeypatch.chdir(ROOT)
    monkeypatch.setattr("sys.argv", ["demo.py"])
    out = io.StringIO()
    with contextlib.redirect_stdout(out), pytest.raises(SystemExit) as done:
        runpy.run_path(str(ROOT / "scripts" / "demo.py"), run_name="__main__")
    assert done.value.code in (0, None)
    printed = out.getvalue().splitlines()
    start = printed.index(shown[0])
    assert printed[start : start + len(shown)] == shown


def test_the_readme_links_name_files():
    """Every relative link and picture of the README names a file or folder of the checkout."""
    targets = re.findall(r"\]\(([^)#\s]+)(?:#[^)]*)?\)", README)
    local = [t for t in targets if "://" not in t]
    assert local, "the README links into the manual"
    missing = [t for t in local if not (ROOT / t).exists()]
    assert not missing, missing
