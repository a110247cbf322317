"""Command line: ``boomkit`` and its subcommands (``info``, ``pose``, ``worst``, ``reach`` …).

A thin layer over the Python API: every subcommand parses its options, calls
:mod:`boomkit`, and formats the result. Bad input of any kind ends in one line on
stderr and exit status 2.

One module per subcommand holds its options (``add_parser``), its ``cmd_*`` function
and its examples; :mod:`boomkit.cli.common` what they share, and
:mod:`boomkit.cli.loads` the load-case options. :data:`SUMMARIES` holds each
subcommand's line in ``boomkit --help``.

:func:`main` imports only the module of the subcommand it runs (``boomkit pose`` does
not load the calibration, the study writer or the viewer): the others appear in the
parser by their name and summary alone, which is all that ``boomkit --help`` and an
unknown command's error show. :func:`get_argument_parser` builds the whole parser
(every subcommand's options), and :data:`COMMANDS` and :data:`EXAMPLES` import every
command module on first use. Importing this package imports :mod:`boomkit.cli.common`,
and with it numpy and Pinocchio: :mod:`boomkit.entry` does so while Ctrl-C is still
handled quietly.
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence
from types import ModuleType
from typing import Any

from boomkit.cli.common import Parser, run

__all__ = ["COMMANDS", "EXAMPLES", "SUMMARIES", "get_argument_parser", "main"]

#: Each subcommand's line in ``boomkit --help``, in the order it lists them.
SUMMARIES = {
    "info": "joints, links, masses and beam properties of a boom",
    "pose": "rigid, deflected and compensated endpoint at one pose",
    "sensors": "compensation angles from simulated inclinometers, methods ①②③",
    "view": "rigid, deflected and compensated boom in a browser (meshcat)",
    "study": "a grid or random set of poses × load cases, to CSV",
    "worst": "the largest deviation, residual, torque or utilisation over the joint ranges, "
    "found by a search",
    "reach": "joint commands that put the deflected endpoint on a target point",
    "path": "a joint trajectory whose deflected endpoint follows a polyline, to CSV",
    "sweep": "many booms from one spec (varied keys), each studied, one row per design",
    "make-urdf": "a boom URDF with <beam> elements from a TOML spec",
    "calibrate": "fit every flexible link's luffing EI to measured deviations",
}


def _module(name: str) -> ModuleType:
    """The module of subcommand ``name`` (``make-urdf`` is :mod:`boomkit.cli.make_urdf`)."""
    from importlib import import_module

    return import_module(f"boomkit.cli.{name.replace('-', '_')}")


def __getattr__(name: str) -> Any:
    # Both import every command module, so they are made on first use: COMMANDS, the
    # subcommands' modules in the order `boomkit --help` lists them; EXAMPLES, the worked
    # examples closing each one's --help (empty for one that has none, which a test refuses).
    if name == "COMMANDS":
        value: Any = tuple(_module(command) for command in SUMMARIES)
    elif name == "EXAMPLES":
        value = {m.NAME: getattr(m, "EXAMPLES", "") for m in __getattr__("COMMANDS")}
    else:
        raise AttributeError(f"module 'boomkit.cli' has no attribute '{name}'")
    globals()[name] = value
    return value


def _version() -> str:
    """The installed boomkit's version (``unknown`` when run from a bare checkout)."""
    import importlib.metadata

    try:
        return importlib.metadata.version("boomkit")
    except importlib.metadata.PackageNotFoundError:
        return "unknown"


class _Version(argparse._VersionAction):
    """``--version``, which reads the installed version only when asked (it takes ~10 ms)."""

    def __call__(self, *args: Any, **kwargs: Any) -> None:
        self.version = f"boomkit {_version()}"
        super().__call__(*args, **kwargs)


def get_argument_parser(only: str | None = None) -> argparse.ArgumentParser:
    """The ``boomkit`` argument parser with its subcommands.

    Args:
        only: build this subcommand's options alone (importing its module alone); the
            others are there by name and summary, enough for ``boomkit --help`` and for
            the choice. ``None``: every subcommand with its options.
    """
    parser = Parser(
        prog="boomkit",
        description="Static deflection of booms with long flexible links, from URDF.",
    )
    parser.add_argument("--version", action=_Version)
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", required=True)
    for name, summary in SUMMARIES.items():
        if only is None or name == only:
            _module(name).add_parser(sub)
        else:
            sub.add_parser(name, help=summary)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Run the ``boomkit`` command line; return its exit status."""
    argv = list(sys.argv[1:] if argv is None else argv)
    # The subcommand is the first word that is no option (none of boomkit's own options
    # takes a value); a word that names none builds no subcommand's options.
    chosen = next((word for word in argv if not word.startswith("-")), None)
    args = get_argument_parser(chosen if chosen in SUMMARIES else "").parse_args(argv)
    if not hasattr(args, "func"):  # argparse chose another word: parse with every command
        args = get_argument_parser().parse_args(argv)
    return run(args)
