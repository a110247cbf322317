"""The manual: its Python runs, its pages are in the nav, its output comes from runs.

The site itself is built by ``scripts/docs.sh`` (``mkdocs build --strict``, in CI); these
checks need no MkDocs.
"""

from __future__ import annotations

import importlib.util
import re
import runpy
import sys
from pathlib import Path
from types import ModuleType

import pytest
from conftest import ROOT

DOCS = ROOT / "docs"
DEVELOPER = DOCS / "developer.md"
#: Pages written by a script, not by hand.
GENERATED = {DOCS / "paper" / "report.md"}
_SNIPPET = re.compile(r'^--8<-- "([^"]+)"$', re.MULTILINE)


def _python_blocks(path: Path) -> list[str]:
    return re.findall(r"^```python\n(.*?)^```", path.read_text(encoding="utf-8"), re.M | re.S)


def _script(name: str) -> ModuleType:
    """A module of scripts/ (not a package), imported by path."""
    spec = importlib.util.spec_from_file_location(name, ROOT / "scripts" / f"{name}.py")
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    sys.modules[name] = module  # dataclasses look their module up
    spec.loader.exec_module(module)
    return module


def _pages() -> list[Path]:
    return sorted(p for p in DOCS.rglob("*.md") if "_generated" not in p.parts)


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


_BLOCKS = [
    pytest.param(page, k, code, id=f"{page.relative_to(DOCS)}:{k}")
    for page in _pages()
    if page != DEVELOPER
    for k, code in enumerate(_python_blocks(page))
    if not _SNIPPET.match(code)  # a script of examples/, which tests/test_examples.py runs
]


@pytest.mark.parametrize(("page", "k", "code"), _BLOCKS)
def test_a_python_block_of_the_manual_runs(
    page: Path,
    k: int,
    code: str,
    monkeypatch: pytest.MonkeyPatch,
    capsys: pytest.CaptureFixture[str],
) -> None:
    """Every ```python block of the manual runs from the repository's root.

    A block that cannot run here (a notebook's own meshcat) is fenced ``{.python .notest}``;
    a ``print(...)  # TEXT`` line says what it prints: TEXT is in the output.
    """
    monkeypatch.chdir(ROOT)
    exec(compile(code, f"{page.relative_to(ROOT)}[{k}]", "exec"), {"__name__": "docs"})
    out = capsys.readouterr().out
    for said in re.findall(r"^print\(.*\)  # (.+)$", code, re.MULTILINE):
        assert said in out, (said, out)


def test_the_manual_has_python_to_run() -> None:
    """The API tour, the studies' page and the home page have runnable blocks."""
    pages = {p.relative_to(DOCS).as_posix() for p, _, _ in (b.values for b in _BLOCKS)}
    assert {"python.md", "howto/study.md", "index.md"} <= pages


def test_every_page_is_in_the_nav_and_every_nav_entry_is_a_page() -> None:
    """mkdocs.yml's nav lists each page of docs/ once, and only pages that exist."""
    config = (ROOT / "mkdocs.yml").read_text(encoding="utf-8")
    nav = config.split("\nnav:\n", 1)[1]
    listed = re.findall(r":\s+(\S+\.md)\s*$", nav, re.MULTILINE)
    assert len(listed) == len(set(listed))
    pages = {p.relative_to(DOCS).as_posix() for p in _pages()}
    assert set(listed) == pages


def test_the_cli_reference_is_written_from_the_parser() -> None:
    """The reference page asks for the generated text, which has every command and option."""
    import argparse

    from boomkit.cli import get_argument_parser

    hooks = _script("docs_hooks")
    assert hooks.MARKER in (DOCS / "reference" / "cli.md").read_text(encoding="utf-8")
    text = hooks.cli_markdown()
    (sub,) = [
        a for a in get_argument_parser()._actions if isinstance(a, argparse._SubParsersAction)
    ]
    assert sub.choices
    for name, parser in sub.choices.items():
        section = text.split(f"## `boomkit {name}`\n", 1)[1].split("\n## ", 1)[0]
        cells = re.findall(r"^\| <code>(.*?)</code> \|", section, re.MULTILINE)
        spelled = {word.rstrip(",") for cell in cells for word in cell.split()}
        for action in parser._actions:
            for option in action.option_strings:
                if option not in ("-h", "--help"):
                    assert option in spelled, (name, option)
        if parser.epilog:
            assert parser.epilog.strip() in section, name
    assert "&lt;beam&gt;" in text  # a word of the help, not an HTML tag


def test_the_pages_include_output_from_runs_only() -> None:
    """Each ``--8<--`` names a file of examples/ or what scripts/docs_outputs.py writes."""
    outputs = _script("docs_outputs")
    written = {f"{r.name}.txt" for r in outputs.RUNS} | {f"{e}.txt" for e in outputs.EXAMPLES}
    included = set()
    for page in _pages():
        for name in _SNIPPET.findall(page.read_text(encoding="utf-8")):
            included.add(name)
            assert name in written or (ROOT / "examples" / name).is_file(), (page, name)
    assert {"demo.txt", "reach-24m.txt", "tutorial-make-urdf.txt"} <= included
    # Every run is shown somewhere: none is computed for nothing.
    assert written <= included


def test_the_site_builds_strict_offline_in_ci_and_is_not_committed() -> None:
    """CI runs scripts/docs.sh, which builds with --strict; nothing fetches; output ignored."""
    docs_sh = (ROOT / "scripts" / "docs.sh").read_text(encoding="utf-8")
    assert "mkdocs build --strict" in docs_sh and "scripts/docs_outputs.py" in docs_sh
    ci = (ROOT / ".ci" / "run").read_text(encoding="utf-8")
    assert ci.index("scripts/test.sh") < ci.index("scripts/docs.sh")
    config = (ROOT / "mkdocs.yml").read_text(encoding="utf-8")
    assert re.search(r"^  font: false$", config, re.MULTILINE)  # no web fonts
    plugins = config.split("\nplugins:\n", 1)[1].split("\n\n", 1)[0]
    assert not re.search(r"^\s+- (social|privacy|offline|optimize)\b", plugins, re.MULTILINE)
    ignored = (ROOT / ".gitignore").read_text(encoding="utf-8").split()
    assert {"site/", "docs/_generated/"} <= set(ignored)
