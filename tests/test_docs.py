"""The developer guide's Python example runs as written and prints what it says."""

from __future__ import annotations

import re
import runpy
from pathlib import Path

import pytest
from conftest import ROOT

DEVELOPER = ROOT / "docs" / "developer.md"


def _python_blocks(path: Path) -> list[str]:
    return re.findall(r"```python\n(.*?)```", path.read_text(encoding="utf-8"), re.DOTALL)


def test_the_load_kind_example_runs_and_matches_the_line_mass(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    """The guide's own load kind (ice) bends the boom exactly as the equivalent line mass."""
    (block,) = _python_blocks(DEVELOPER)
    script = tmp_path / "example.py"
    script.write_text(block, encoding="utf-8")
    monkeypatch.chdir(ROOT)
    runpy.run_path(str(script), run_name="__main__")
    out = capsys.readouterr().out
    ice, concrete = re.findall(r"([\d.]+) mm", out)
    assert ice == concrete and float(ice) > 0
