"""``boomkit path``: a joint trajectory whose deflected endpoint follows a polyline."""

from __future__ import annotations

import argparse
import math
import sys
from typing import TYPE_CHECKING, Any

import numpy as np

from boomkit.boom import MAX_PATH_SAMPLES, load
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
from boomkit.files import atomic_stream, check_writable, refuse_overwriting_input

if TYPE_CHECKING:
    from boomkit.targets import Trajectory

NAME = "path"
EXAMPLES = (
    "examples:\n"
    f"  boomkit path {B} --waypoints slab.csv --step 0.1 -o trajectory.csv\n"
    f"  boomkit path {B} --waypoints slab.csv --pitch -90 --line-mass 29.5 -o traj.csv"
)


def add_parser(subparsers: Any) -> None:
    """Add ``path`` to the ``boomkit`` subcommands."""
    parser = add_command(subparsers, NAME, EXAMPLES, cmd_path)
    add_boom_arguments(parser)
    parser.add_argument(
        "--waypoints", required=True, metavar="FILE.csv",
        help="CSV of the polyline: columns x, y, z [m], optionally pitch [deg]",
    )  # fmt: skip
    parser.add_argument(
        "--step", type=number, default=0.1, metavar="M",
        help="largest distance between samples along the polyline [m]",
    )  # fmt: skip
    parser.add_argument(
        "--max-joint-step", type=number, default=5.0, metavar="DEG",
        help="stop where a joint would move more than this between samples [deg]",
    )  # fmt: skip
    parser.add_argument(
        "--max-samples", type=int, default=MAX_PATH_SAMPLES, metavar="N",
        help="refuse paths of more samples than this, waypoints included, before any work "
        f"(default: {MAX_PATH_SAMPLES:,}, minutes of work)",
    )  # fmt: skip
    add_target_arguments(parser, path=True)
    add_load_arguments(parser)
    add_theory_argument(parser)
    parser.add_argument("-o", "--output", required=True, metavar="FILE.csv", help="trajectory CSV")


def cmd_path(args: argparse.Namespace) -> int:
    """``boomkit path``: a trajectory along a polyline of endpoint targets, to CSV."""
    from boomkit.targets import path_csv, read_waypoints

    refuse_overwriting_input(args.output, args.urdf, args.beams, args.waypoints)
    check_writable(args.output, "-o")
    boom = load(args.urdf, args.beams)
    q_from, pitch = target_options(boom, args)
    points, pitches = read_waypoints(args.waypoints)
    if pitch is not None:
        pitches = np.full(points.shape[0], pitch)
    max_step = args.max_joint_step if args.rad else math.radians(args.max_joint_step)
    ang = angular(boom)
    # The rows go to a file beside -o as they are done, which appears whole at the end;
    # a refusal, a failure or Ctrl-C on the way removes it and leaves -o as it was.
    with (
        atomic_stream(args.output, "the trajectory") as out,
        progress(None, "path", unit="sample") as bar,
    ):

        def rows(block: Trajectory, first: int, previous: np.ndarray | None) -> None:
            out.write(path_csv(block, ang, first, previous, header=first == 0))

        def advance(done: int, planned: int) -> None:
            # Called per sample (a tenth of a second each); tqdm redraws once a second.
            bar.total = planned
            bar.update(done - bar.n)

        result = boom.path(
            points, args.step, pitches, q_from, load_case(args), args.frame, args.theory,
            max_joint_step=max_step, allow_large_deflection=args.allow_large_deflection,
            max_samples=args.max_samples, on_rows=rows, progress=advance,
        )  # fmt: skip
        done = result.q.shape[0]
        if not done:
            out.discard()
    mm = 1000.0
    if result.stopped:
        kept = f"the {done} samples done are in {args.output}" if done else "nothing was written"
        print(
            f"boomkit: path stopped after {done} of {result.planned} samples: {result.stopped}; "
            f"{kept}",
            file=sys.stderr,
        )
        return 1
    print(
        f"wrote {args.output}: {done} samples over {result.s[-1]:.3f} m; deflected endpoint "
        f"misses by at most {result.miss.max() * mm:.6f} mm; rigid IK would miss by up to "
        f"{result.rigid_miss.max() * mm:.1f} mm"
    )
    largest = np.abs(result.dq).max(axis=0)
    print(
        "largest change between samples: "
        + ", ".join(
            f"{n} {v}" for n, v in zip(boom.joint_names, to_user(boom, largest), strict=True)
        )
    )
    return 0
