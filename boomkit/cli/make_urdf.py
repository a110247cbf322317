"""``boomkit make-urdf``: a boom URDF with ``<beam>`` elements from a TOML spec."""

from __future__ import annotations

import argparse
from typing import Any

import numpy as np

from boomkit.cli.common import add_command
from boomkit.files import refuse_overwriting_input

NAME = "make-urdf"
EXAMPLES = (
    "examples:\n"
    "  boomkit make-urdf urdf/specs/boom_36m_4r.toml -o boom_36m.urdf\n"
    "  boomkit make-urdf my_boom.toml -o my_boom.urdf && boomkit info my_boom.urdf"
)


def add_parser(subparsers: Any) -> None:
    """Add ``make-urdf`` to the ``boomkit`` subcommands."""
    parser = add_command(subparsers, NAME, EXAMPLES, cmd_make_urdf)
    parser.add_argument("spec", help="boom spec (TOML): slewing joint, sections, end hose")
    parser.add_argument("-o", "--output", required=True, metavar="OUT.urdf", help="URDF to write")


def cmd_make_urdf(args: argparse.Namespace) -> int:
    """``boomkit make-urdf``: generate a boom URDF from a spec, check it by loading it back."""
    from boomkit.boom import Boom
    from boomkit.generator import read_spec, write_urdf

    refuse_overwriting_input(args.output, args.spec)
    spec = read_spec(args.spec)
    states = []

    def sags(boom: Boom) -> None:
        # The pose reported below is part of the check: a boom that cannot take it
        # (a unit slip) is refused before anything is written.
        states.append(boom.pose(np.zeros(len(boom.joint_names)), allow_outside_limits=True))

    boom = write_urdf(spec, args.output, check=sags)
    state = states[0]
    print(
        f"wrote {args.output}: {len(spec.sections)} sections, reach "
        f"{sum(s.length for s in spec.sections):.3f} m, total mass {boom.total_mass:.1f} kg; "
        f"fully extended and horizontal it sags {state.deviation * 1000:.1f} mm"
    )
    for s in spec.sections:
        print(
            f"  {s.name:<10} L {s.length:6.3f} m  A {s.A:.5f} m²  EI {s.E * s.I:.4g} N·m²  "
            f"EI_lat {s.E * s.I_lateral:.4g} N·m²  J {s.J:.4g} m⁴  mass {s.mass:.1f} kg"
        )
    return 0
