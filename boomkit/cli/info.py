"""``boomkit info``: the joints, links, masses and beam properties of a boom."""

from __future__ import annotations

import argparse
import math
from typing import Any

from boomkit.boom import load
from boomkit.cli.common import B, add_boom_arguments, add_command
from boomkit.files import to_json

NAME = "info"
EXAMPLES = f"examples:\n  boomkit info {B}\n  boomkit info {B} --json"


def add_parser(subparsers: Any) -> None:
    """Add ``info`` to the ``boomkit`` subcommands."""
    parser = add_command(subparsers, NAME, EXAMPLES, cmd_info)
    add_boom_arguments(parser)
    parser.add_argument("--json", action="store_true", help="print one JSON object (SI units)")


def cmd_info(args: argparse.Namespace) -> int:
    """``boomkit info``: print the boom's joints, links and beam properties."""
    from boomkit.info import describe  # its dataclasses cost every command's start

    info = describe(load(args.urdf, args.beams))
    if args.json:
        print(to_json(info.to_dict()))
        return 0
    print(
        f"{info.urdf}: {info.name}, {len(info.joints)} joints, {len(info.flexible)} flexible links"
    )
    print()
    print(f"{'joint':<24} {'type':<10} {'lower':>12} {'upper':>12}")
    for j in info.joints:
        if j.type == "prismatic":
            lo, hi = f"{j.lower:.4f} m", f"{j.upper:.4f} m"
        else:
            lo = "-inf" if math.isinf(j.lower) else f"{math.degrees(j.lower):.2f}°"
            hi = "inf" if math.isinf(j.upper) else f"{math.degrees(j.upper):.2f}°"
        print(f"{j.name:<24} {j.type:<10} {lo:>12} {hi:>12}")
    print()
    print(
        f"{'link':<24} {'mass [kg]':>10} {'L [m]':>8} {'EI [N·m²]':>10} {'EI_lat':>10} "
        f"{'EA [N]':>10} {'A [m²]':>9}"
    )

    def fmt(v: float | None) -> str:
        return "—" if v is None else f"{v:.3g}"

    for link in info.links:
        beam = link.beam
        if beam is None:
            print(f"{link.name:<24} {link.mass:>10.2f} {'rigid':>8}")
            continue
        print(
            f"{link.name:<24} {link.mass:>10.2f} {link.length:>8.3f} {beam.EI:>10.3g} "
            f"{beam.EI_lateral:>10.3g} {fmt(beam.EA):>10} {fmt(beam.A):>9}"
        )
    print()
    print(f"total mass {info.total_mass:.2f} kg; endpoint frame '{info.default_frame}'")
    return 0
