"""The load-case options of every command, and the load cases they make.

Every reference to the individual load flags (``--density``, ``--payload``,
``--line-mass``, ``--wind-pressure``, ``--wind-direction``, ``--tip-force``) is in
this module: the commands call :func:`add_load_arguments`, :func:`load_case`,
:func:`load_cases`, :func:`load_case_count` and :func:`load_summary` only, so that
the flags can change (or come from elsewhere) here alone.
"""

from __future__ import annotations

import argparse

from boomkit.cli.common import number
from boomkit.model import Load

__all__ = ["add_load_arguments", "load_case", "load_case_count", "load_cases", "load_summary"]


def add_load_arguments(parser: argparse.ArgumentParser, many: bool = False) -> None:
    """The load options: masses, then wind and a force at the endpoint.

    Args:
        parser: the command's parser.
        many: the study form, where ``--density`` and ``--payload`` take several values
            and every combination is one load case (:func:`load_cases`); otherwise one
            load case (:func:`load_case`).
    """
    if many:
        parser.add_argument(
            "--density",
            type=number,
            nargs="+",
            metavar="KG_M3",
            help="equivalent densities [kg/m³]",
        )
        parser.add_argument("--payload", type=number, nargs="+", metavar="KG", help="payloads [kg]")
        parser.add_argument(
            "--line-mass", type=number, default=0.0, metavar="KG_PER_M", help="line mass [kg/m]"
        )
    else:
        parser.add_argument(
            "--density",
            type=number,
            metavar="KG_M3",
            help="equivalent density of every flexible link [kg/m³] (mass = density × A × L)",
        )
        parser.add_argument(
            "--payload",
            type=number,
            default=0.0,
            metavar="KG",
            help="point mass at the endpoint [kg]",
        )
        parser.add_argument(
            "--line-mass",
            type=number,
            default=0.0,
            metavar="KG_PER_M",
            help="mass added along every flexible link [kg/m], e.g. concrete in the pipeline",
        )
    parser.add_argument(
        "--wind-pressure",
        type=number,
        default=0.0,
        metavar="PA",
        help="wind pressure on every flexible link's side area [Pa] (250 Pa ≈ 20 m/s)",
    )
    parser.add_argument(
        "--wind-direction",
        type=number,
        nargs=3,
        default=(0.0, 1.0, 0.0),
        metavar=("X", "Y", "Z"),
        help="wind direction in the base frame (default 0 1 0)",
    )
    parser.add_argument(
        "--tip-force",
        type=number,
        nargs=3,
        default=(0.0, 0.0, 0.0),
        metavar=("FX", "FY", "FZ"),
        help="force at the endpoint, base frame [N]",
    )


def load_case(args: argparse.Namespace) -> Load:
    """The one load case of :func:`add_load_arguments`' options."""
    return Load(
        density=args.density,
        payload=args.payload,
        line_mass=args.line_mass,
        wind_pressure=args.wind_pressure,
        wind_direction=tuple(args.wind_direction),
        tip_force=tuple(args.tip_force),
    )


def load_cases(args: argparse.Namespace) -> tuple[Load, ...]:
    """Every load case of the ``many`` options: each density × payload."""
    from boomkit.study import load_cases as combinations

    return combinations(
        args.density,
        args.payload,
        args.line_mass,
        wind_pressure=args.wind_pressure,
        wind_direction=tuple(args.wind_direction),
        tip_force=tuple(args.tip_force),
    )


def load_case_count(args: argparse.Namespace) -> int:
    """How many load cases :func:`load_cases` makes, before any is made (and checked)."""
    return len(args.density or [None]) * len(args.payload or [None])


def load_summary(args: argparse.Namespace) -> str:
    """The masses of the one load case, as ``pose`` prints them."""
    density = "URDF masses" if args.density is None else f"density {args.density:g} kg/m³"
    return (
        f"{density}, payload {args.payload:g} kg, line mass added {args.line_mass:g} kg/m "
        "(beyond the masses the URDF holds)"
    )
