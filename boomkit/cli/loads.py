"""The load-case options of every command, and the load cases they make.

The options are the registered load kinds' own (:data:`boomkit.loads.TERMS`): each
kind declares its flag, parses its values and makes its terms, so a new kind reaches
every command without an edit here. The commands call :func:`add_load_arguments`,
:func:`load_case`, :func:`load_cases`, :func:`load_case_count` and
:func:`load_summary` only.
"""

from __future__ import annotations

import argparse

from boomkit.loads import Load, load_cases_from_arguments
from boomkit.loads import add_load_arguments as _add_term_arguments

__all__ = ["add_load_arguments", "load_case", "load_case_count", "load_cases", "load_summary"]


def add_load_arguments(parser: argparse.ArgumentParser, many: bool = False) -> None:
    """Every load kind's options.

    Args:
        parser: the command's parser.
        many: the study form, where a kind's case option (``--density``, ``--payload``)
            takes several values and every combination is one load case
            (:func:`load_cases`); otherwise one load case (:func:`load_case`).
    """
    _add_term_arguments(parser, many)


def load_case(args: argparse.Namespace) -> Load:
    """The one load case of :func:`add_load_arguments`' options."""
    (case,) = load_cases_from_arguments(args, many=False)
    return case


def load_cases(args: argparse.Namespace) -> tuple[Load, ...]:
    """Every load case of the ``many`` options: each combination of the case options."""
    return load_cases_from_arguments(args, many=True)


def load_case_count(args: argparse.Namespace) -> int:
    """How many load cases :func:`load_cases` makes."""
    return len(load_cases(args))


def load_summary(args: argparse.Namespace) -> str:
    """The one load case in words, every term with its scope, as ``pose`` prints it."""
    return load_case(args).describe() + " (beyond the URDF's masses unless a density replaces them)"
