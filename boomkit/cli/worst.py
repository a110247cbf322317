"""``boomkit worst``: the largest deviation, residual or torque over the joint ranges, searched."""

from __future__ import annotations

import argparse
import math
import sys
from typing import Any

from boomkit.boom import load
from boomkit.cli.common import (
    B,
    add_boom_arguments,
    add_command,
    add_frame_argument,
    add_theory_argument,
    angular,
    seed,
)
from boomkit.cli.loads import add_load_arguments, load_case, load_summary
from boomkit.files import to_json
from boomkit.worst import MAX_SAMPLES, SAMPLES, STARTS, Worst, describe_search

NAME = "worst"
EXAMPLES = (
    "examples:\n"
    f"  boomkit worst {B}\n"
    f"  boomkit worst {B} --of torque:j1 --payload 200 --line-mass 29.5\n"
    f"  boomkit worst {B} --of residual:paper --theory second-order --json"
)


def whole(minimum: int, maximum: int) -> Any:
    """A command-line count: a whole number from ``minimum`` to ``maximum``."""

    def parse(text: str) -> int:
        try:
            value = int(text)
        except ValueError:
            value = minimum - 1
        if not minimum <= value <= maximum:
            raise argparse.ArgumentTypeError(
                f"invalid count: '{text}' (give a whole number from {minimum} to {maximum:,})"
            )
        return value

    return parse


def add_parser(subparsers: Any) -> None:
    """Add ``worst`` to the ``boomkit`` subcommands."""
    parser = add_command(subparsers, NAME, EXAMPLES, cmd_worst)
    add_boom_arguments(parser)
    parser.add_argument(
        "--of", default="deviation", metavar="QUANTITY",
        help="what to maximise: deviation (of the endpoint), residual:paper or "
        "residual:exact (after that compensation), torque:JOINT (a joint's holding torque "
        "magnitude; JOINT its name or qK), utilisation:LINK (its largest stress over f_y; "
        "needs W and f_y in its <beam>)",
    )  # fmt: skip
    add_frame_argument(parser)
    add_load_arguments(parser)
    add_theory_argument(parser)
    parser.add_argument(
        "--samples", type=whole(1, MAX_SAMPLES), default=SAMPLES, metavar="N",
        help="quasi-random poses the search starts from",
    )  # fmt: skip
    parser.add_argument(
        "--starts", type=whole(1, 1000), default=STARTS, metavar="N",
        help="best poses of the sample refined by the local search",
    )  # fmt: skip
    parser.add_argument("--seed", type=seed, default=0, metavar="K", help="the sample's seed, ≥ 0")
    parser.add_argument("--json", action="store_true", help="print one JSON object (SI units)")


def value_text(worst: Worst, value: float) -> str:
    """A value as a user reads it: millimetres, kN·m or kN, or a ratio (a utilisation)."""
    if worst.unit == "m":
        return f"{value * 1000:.4f} mm"
    if worst.unit == "1":
        return f"{value:.4f}"
    return f"{value / 1000:.4f} k{worst.unit}"


def cmd_worst(args: argparse.Namespace) -> int:
    """``boomkit worst``: the maximum of a quantity over the joint ranges, searched."""
    from tqdm import tqdm

    boom = load(args.urdf, args.beams)
    bar = tqdm(
        unit="iteration", disable=not sys.stderr.isatty(), file=sys.stderr, leave=False, total=None
    )

    def progress(done: int, most: int) -> None:
        bar.update(done - bar.n)

    try:
        worst = boom.worst(
            args.of, load_case(args), args.frame, args.theory, args.samples, args.starts,
            args.seed, args.allow_large_deflection, progress,
        )  # fmt: skip
    finally:
        bar.close()
    if args.json:
        print(to_json(worst.to_dict()))
        return 0
    print(f"{boom.urdf_path.name}: the largest {worst.description} over the joint ranges")
    print(f"{worst.theory} statics; {load_summary(args)}")
    print()
    print(f"{'joint':<16} {'worst pose':>12} {'range':>26}")
    for name, v, lo, hi, ang in zip(
        boom.joint_names, worst.q, boom.lower, boom.upper, angular(boom), strict=True
    ):
        if ang:
            cells = [f"{math.degrees(x):.4f}°" for x in (v, lo, hi)]
        else:
            cells = [f"{x:.4f} m" for x in (v, lo, hi)]
        limit = "  at a limit" if name in worst.at_limit else ""
        print(f"{name:<16} {cells[0]:>12} {cells[1]:>12} … {cells[2]:>11}{limit}")
    print()
    print(f"{worst.quantity}: {value_text(worst, worst.value)}")
    print(
        f"best of the sample: {value_text(worst, worst.sample_value)} (the search added "
        f"{value_text(worst, worst.gain)})"
    )
    print(f"found from {describe_search(worst)}")
    return 0
