"""Command line: ``boomkit`` and its subcommands (``info``, ``pose``, ``worst``, ``reach`` …).

A thin layer over the Python API: every subcommand parses its options, calls
:mod:`boomkit`, and formats the result. Bad input of any kind ends in one line on
stderr and exit status 2.

One module per subcommand holds its options (``add_parser``), its ``cmd_*`` function
and its examples; :mod:`boomkit.cli.common` what they share, and
:mod:`boomkit.cli.loads` the load-case options.

Importing this package imports every command module, and with them numpy and
Pinocchio: :mod:`boomkit.entry` does so while Ctrl-C is still handled quietly.
"""

from __future__ import annotations

import argparse
from collections.abc import Sequence

from boomkit.cli import (
    calibrate,
    info,
    make_urdf,
    path,
    pose,
    reach,
    sensors,
    study,
    sweep,
    view,
    worst,
)
from boomkit.cli.common import Parser, run

__all__ = ["COMMANDS", "EXAMPLES", "get_argument_parser", "main"]

#: The subcommands' modules, in the order ``boomkit --help`` lists them.
COMMANDS = (info, pose, sensors, view, study, worst, reach, path, sweep, make_urdf, calibrate)

#: Worked examples closing each subcommand's --help (empty for one that has none,
#: which a test refuses).
EXAMPLES = {m.NAME: getattr(m, "EXAMPLES", "") for m in COMMANDS}


def _version() -> str:
    """The installed boomkit's version (``unknown`` when run from a bare checkout)."""
    import importlib.metadata

    try:
        return importlib.metadata.version("boomkit")
    except importlib.metadata.PackageNotFoundError:
        return "unknown"


def get_argument_parser() -> argparse.ArgumentParser:
    """The ``boomkit`` argument parser with its subcommands."""
    parser = Parser(
        prog="boomkit",
        description="Static deflection of booms with long flexible links, from URDF.",
    )
    parser.add_argument("--version", action="version", version=f"boomkit {_version()}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", required=True)
    for module in COMMANDS:
        module.add_parser(sub)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Run the ``boomkit`` command line; return its exit status."""
    args = get_argument_parser().parse_args(argv)
    return run(args)
