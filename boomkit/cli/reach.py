"""``boomkit reach``: joint commands that put the deflected endpoint on a target point."""

from __future__ import annotations

import argparse
import math
import sys
from typing import TYPE_CHECKING, Any, TextIO

import numpy as np

from boomkit.boom import load
from boomkit.cli.common import (
    B,
    add_boom_arguments,
    add_command,
    add_target_arguments,
    add_theory_argument,
    angular,
    number,
    progress,
    target_options,
    to_user,
)
from boomkit.cli.loads import add_load_arguments, load_case
from boomkit.errors import BoomkitError
from boomkit.files import to_json

if TYPE_CHECKING:
    from boomkit.boom import Boom
    from boomkit.targets import Reach

NAME = "reach"
EXAMPLES = (
    "examples:\n"
    f"  boomkit reach {B} --target 15 0 8\n"
    f"  boomkit reach {B} --target 15 0 8 --pitch -60 --line-mass 29.5 --json\n"
    f"  boomkit reach {B} --target 15 0 8 --from 0 60 -40 -80\n"
    f"  boomkit reach {B} --target 15 0 8 --view reach.png"
)


def add_parser(subparsers: Any) -> None:
    """Add ``reach`` to the ``boomkit`` subcommands."""
    parser = add_command(subparsers, NAME, EXAMPLES, cmd_reach)
    add_boom_arguments(parser)
    parser.add_argument(
        "--target", nargs=3, type=number, required=True, metavar=("X", "Y", "Z"),
        help="endpoint target in the base frame [m]",
    )  # fmt: skip
    add_target_arguments(parser)
    add_load_arguments(parser)
    add_theory_argument(parser)
    parser.add_argument("--json", action="store_true", help="print one JSON object (SI units)")
    parser.add_argument(
        "--view", nargs="?", const="", metavar="FILE",
        help="then draw the answer as `boomkit view --q COMMAND --target X Y Z` does: the bent "
        "boom at the command and the target (a blue ring and cross). Alone: served and opened "
        "in a browser, as `boomkit view` (Ctrl-C to stop); FILE.html or FILE.png: written instead",
    )  # fmt: skip


def cmd_reach(args: argparse.Namespace) -> int:
    """``boomkit reach``: joint commands that put the deflected endpoint on a target."""
    view = args.view
    if view:
        from boomkit.files import check_writable, refuse_overwriting_input

        if not view.lower().endswith((".html", ".png")):
            raise BoomkitError(
                f"--view {view}: give a file ending in .html or .png, or no file to open a browser"
            )
        refuse_overwriting_input(view, args.urdf, args.beams, option="--view")
        check_writable(view, "--view")
    boom = load(args.urdf, args.beams)
    q_from, pitch = target_options(boom, args)
    # Cleared when done: the answer's table follows on the same screen.
    with progress(None, "reach", unit="start", leave=False) as bar:

        def advance(done: int, planned: int) -> None:
            bar.total = planned
            bar.update(done - bar.n)

        result = boom.reach(
            args.target, pitch, q_from, load_case(args), args.frame, args.theory,
            allow_large_deflection=args.allow_large_deflection, progress=advance,
        )  # fmt: skip
    if args.json:
        print(to_json(result.to_dict()))
        return 0 if view is None else _view(boom, args, result, sys.stderr)
    mm = 1000.0
    aim = ", ".join(f"{v:.4f}" for v in result.target)
    print(f"{boom.urdf_path.name}: target ({aim}) m", end="")
    print("" if pitch is None else f", pitch {math.degrees(pitch):.4f}°", end="")
    print(f"; {result.theory} statics")
    rule = (
        "the task takes every joint"
        if pitch is not None and len(boom.joint_names) <= 4
        else ("nearest the reference pose " + ", ".join(to_user(boom, result.q_from)))
    )
    print(f"redundancy: {rule}")
    print()
    print(f"{'joint':<16} {'command':>12} {'rigid IK':>12} {'difference':>14}")
    for name, qc, qr, ang in zip(
        boom.joint_names, result.q_command, result.rigid_q, angular(boom), strict=True
    ):
        if ang:
            cells = (f"{math.degrees(qc):.4f}°", f"{math.degrees(qr):.4f}°")
            diff = f"{1000 * math.degrees(qc - qr):.2f} mdeg"
        else:
            cells, diff = (f"{qc:.4f} m", f"{qr:.4f} m"), f"{(qc - qr) * mm:.2f} mm"
        print(f"{name:<16} {cells[0]:>12} {cells[1]:>12} {diff:>14}")
    print()
    print(f"residual of the deflected endpoint at the command: {result.residual * mm:.6f} mm")
    if not math.isnan(result.pitch):
        print(f"last link's pitch at the command: {math.degrees(result.pitch):.4f}°")
    reaches = "" if result.rigid_reaches else " (the rigid boom cannot reach the target)"
    print(f"rigid IK (deflection ignored) misses by {result.rigid_miss * mm:.1f} mm{reaches}")
    if result.limited:
        print(f"on a limit: {', '.join(result.limited)}")
    return 0 if view is None else _view(boom, args, result, sys.stdout)


def _view(boom: Boom, args: argparse.Namespace, result: Reach, out: TextIO) -> int:
    """``--view``: the bent boom at the command and the target, as ``boomkit view`` draws it."""
    from boomkit.cli.view import Still, publish
    from boomkit.scene import command_scene

    scene = command_scene(
        boom, result.q_command, result.target, load_case(args), args.frame, result.theory,
        allow_large_deflection=args.allow_large_deflection,
    )  # fmt: skip
    q = result.q_command
    shown = [[round(float(v), 4) + 0.0 for v in np.where(angular(boom), np.degrees(q), q)]]
    view = args.view
    is_png = view.lower().endswith(".png")
    return publish(
        boom, [scene], shown, None, None, Still(scene, shown[0], ""),
        html=view if view and not is_png else None, png=view if is_png else None,
        out=out,
    )  # fmt: skip
