"""MkDocs hook: the command-line reference, written from boomkit's own argument parser.

``mkdocs.yml`` names this file under ``hooks:``. A page holding the line
``<!-- boomkit-cli -->`` gets, in its place, one section per subcommand of
:func:`boomkit.cli.get_argument_parser` — its one-line help, usage, every option with its
metavar, choices and default, and the examples closing its ``--help`` — so the reference
cannot drift from the parser: a new command or option appears at the next build.

``python scripts/docs_hooks.py`` prints the same Markdown.
"""

from __future__ import annotations

import argparse
import re
import sys
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parents[1]
MARKER = "<!-- boomkit-cli -->"


def _parser() -> argparse.ArgumentParser:
    """The ``boomkit`` parser of this checkout (not of whatever boomkit is installed)."""
    if str(ROOT) not in sys.path:
        sys.path.insert(0, str(ROOT))
    from boomkit.cli import get_argument_parser

    return get_argument_parser()


def _subcommands(parser: argparse.ArgumentParser) -> list[tuple[str, str, argparse.ArgumentParser]]:
    """(name, one-line help, parser) of every subcommand, in ``boomkit --help``'s order."""
    found = []
    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction):
            helps = {a.dest: a.help or "" for a in action._choices_actions}
            for name, sub in action.choices.items():
                found.append((name, helps.get(name, ""), sub))
    return found


def _text(text: str) -> str:
    """Help text as Markdown: ``<beam>`` is a word, not an HTML tag."""
    return text.replace("&", "&amp;").replace("<", "&lt;").replace(">", "&gt;")


def _cell(text: str) -> str:
    """Text for one Markdown table cell."""
    return _text(" ".join(text.split())).replace("|", "\\|")


def _help(action: argparse.Action) -> str:
    """An option's help as ``--help`` expands it, with its default when it does not say it."""
    if not action.help or action.help == argparse.SUPPRESS:
        return ""
    params: dict[str, Any] = dict(vars(action), prog="boomkit")
    if isinstance(params.get("choices"), list | tuple):
        params["choices"] = ", ".join(map(str, params["choices"]))
    text = action.help % params
    default = action.default
    quiet = (None, False, argparse.SUPPRESS, [], ())
    if "default" not in text and not any(default is q or default == q for q in quiet):
        shown = " ".join(map(str, default)) if isinstance(default, list | tuple) else default
        text += f" (default: `{shown}`)"
    return text


def _option(action: argparse.Action) -> str:
    """An option's spelling with its metavar: ``--q Q [Q ...]``, ``-o FILE``."""
    names = ", ".join(action.option_strings) or (action.metavar or action.dest)
    if action.nargs == 0:
        return str(names)
    metavar = action.metavar or (action.dest.upper() if action.option_strings else "")
    if isinstance(metavar, tuple):
        word = " ".join(metavar)
    elif action.nargs in ("+", "*"):
        word = f"{metavar} [{metavar} …]" if action.nargs == "+" else f"[{metavar} …]"
    elif action.nargs == "?":
        word = f"[{metavar}]"
    elif isinstance(action.nargs, int) and action.nargs > 1:
        word = " ".join([str(metavar)] * action.nargs)
    else:
        word = str(metavar)
    return f"{names} {word}".strip() if action.option_strings else str(names)


def command_markdown(name: str, summary: str, parser: argparse.ArgumentParser) -> str:
    """One subcommand's section."""
    lines = [f"## `boomkit {name}`", "", _text(summary[:1].upper() + summary[1:]) + ".", ""]
    # argparse indents the usage's wrapped lines under "usage: "; the block drops that word.
    first, *rest = parser.format_usage().strip().splitlines()
    usage = "\n".join([first.removeprefix("usage: "), *(line[7:] for line in rest)])
    lines += ["```text", usage, "```", ""]
    lines += ["| option | meaning |", "|---|---|"]
    for action in parser._actions:
        if isinstance(action, argparse._HelpAction):
            continue
        spelling = _option(action)
        required = " (required)" if action.required and action.option_strings else ""
        # Brackets as entities: in a table cell Markdown would read [A] [B] as a link.
        code = _cell(spelling).replace("[", "&#91;").replace("]", "&#93;")
        lines.append(f"| <code>{code}</code> | {_cell(_help(action))}{required} |")
    lines.append("")
    if parser.epilog:
        lines += ["```text", parser.epilog.strip(), "```", ""]
    return "\n".join(lines)


def cli_markdown() -> str:
    """The whole reference: ``boomkit --help``'s list, then every subcommand."""
    parser = _parser()
    commands = _subcommands(parser)
    lines = ["| command | what it does |", "|---|---|"]
    lines += [f"| [`{n}`](#boomkit-{n.replace('_', '-')}) | {_cell(h)} |" for n, h, _ in commands]
    lines.append("")
    return "\n".join(lines + [command_markdown(*c) for c in commands])


def on_page_markdown(markdown: str, **_: Any) -> str:
    """MkDocs hook: put the reference where a page asks for it."""
    return markdown.replace(MARKER, cli_markdown()) if MARKER in markdown else markdown


#: A Sphinx role before inline code in a rendered docstring (``:func:`load```).
_ROLE = re.compile(r":(?:func|class|meth|mod|data|attr|exc|obj|py:\w+):(?=<code>)")


def on_page_content(html: str, **_: Any) -> str:
    """MkDocs hook: docstrings name objects with Sphinx roles; show just the name."""
    return _ROLE.sub("", html)


if __name__ == "__main__":
    print(cli_markdown())
