"""``boomkit sweep``: many booms from one spec (varied keys), each studied, one row per design."""

from __future__ import annotations

import argparse
import math
import sys
from typing import Any

from boomkit.cli.common import (
    add_command,
    add_max_poses_argument,
    add_theory_argument,
    number,
    progress,
    seed,
)
from boomkit.cli.loads import add_load_arguments, load_cases
from boomkit.errors import BoomkitError
from boomkit.extras import need
from boomkit.files import check_writable, refuse_overwriting_input

NAME = "sweep"
EXAMPLES = (
    "examples:\n"
    "  boomkit sweep urdf/specs/boom_36m_4r.toml --vary section.1.box.height=0.9:1.3:0.1 "
    "--vary section.2.box.flange=0.010:0.016:0.002 --random 2000 -o designs.csv --plots figs\n"
    "  boomkit sweep my_boom.toml --vary end_hose.mass=0|120|240 --grid 'j1=0:90:10' "
    "--density 9000 --scheduler tcp://10.0.0.5:8786 -o designs.csv"
)


def add_parser(subparsers: Any) -> None:
    """Add ``sweep`` to the ``boomkit`` subcommands."""
    parser = add_command(subparsers, NAME, EXAMPLES, cmd_sweep)
    parser.add_argument("spec", help="boom spec (TOML), as for make-urdf")
    parser.add_argument(
        "--vary", action="append", required=True, metavar="KEY=START:STOP:STEP",
        help="a spec key and its values (inclusive range, or A|B|C); sections count from 1, "
        "e.g. section.1.box.height=0.9:1.3:0.1; repeat for every combination",
    )  # fmt: skip
    poses = parser.add_mutually_exclusive_group(required=True)
    poses.add_argument(
        "--grid", metavar="SPEC", help="JOINT=START:STOP:STEP|A|B,… in degrees (as study's)"
    )
    poses.add_argument(
        "--random", type=int, metavar="N", help="N random poses within each design's ranges"
    )
    parser.add_argument("--seed", type=seed, default=0, metavar="K", help="random seed, ≥ 0")
    add_load_arguments(parser, many=True)
    parser.add_argument(
        "--scheduler", metavar="tcp://HOST:PORT", help="run the designs on a Dask cluster"
    )
    parser.add_argument(
        "-o", "--output", required=True, metavar="FILE.csv", help="one row per design"
    )
    parser.add_argument(
        "--plots", metavar="DIR", help="draw mass against largest deviation into DIR"
    )
    parser.add_argument(
        "--max-utilisation", type=utilisation, metavar="U",
        help="mark the designs whose largest stress over the yield strength passes U "
        "(over_utilisation; the Pareto plot leaves them off its front); needs W and f_y",
    )  # fmt: skip
    add_max_poses_argument(parser, "poses × designs × load cases")
    add_theory_argument(parser, large=False)


def utilisation(text: str) -> float:
    """A utilisation limit: a finite number > 0 (1 is the yield strength)."""
    value = number(text)
    if not (math.isfinite(value) and value > 0):
        raise argparse.ArgumentTypeError(
            f"'{text}' is no utilisation limit: give a number > 0 (1 is the yield strength)"
        )
    return value


def cmd_sweep(args: argparse.Namespace) -> int:
    """``boomkit sweep``: a study of every design a spec's varied keys make, one row each."""
    from pathlib import Path

    from boomkit.generator import read_spec_data
    from boomkit.sweep import (
        Poses,
        columns,
        design_boom,
        designs,
        parse_vary,
        stress_limit,
        write_sweep,
    )

    refuse_overwriting_input(args.output, args.spec)
    check_writable(args.output, "-o")
    if args.plots:
        need("matplotlib")
        if Path(args.plots).exists() and not Path(args.plots).is_dir():
            raise BoomkitError(f"--plots {args.plots}: is a file; give a folder for the figures")
    varies = [parse_vary(v) for v in args.vary]
    repeated = sorted({v.key for v in varies if [w.key for w in varies].count(v.key) > 1})
    if repeated:
        raise BoomkitError(f"--vary {', '.join(repeated)} given more than once; give each once")
    base = read_spec_data(args.spec)
    # The utilisation columns when the spec's booms give W and f_y (else as before).
    limit = stress_limit(design_boom(base, args.spec)[1], args.max_utilisation)
    cols = columns(base, varies, args.spec, limit)
    items = designs(base, varies)
    if args.random is not None and args.random < 1:
        raise BoomkitError(f"--random needs a count ≥ 1, got {args.random}")
    loads = load_cases(args)
    # --max-poses counts every pose evaluation: poses × designs × load cases.
    per = (len(items) * len(loads), f"{len(items)} designs × {len(loads)} load cases")
    poses = Poses(args.grid, args.random or 0, args.seed, args.max_poses, per)
    # A bad grid, or too many poses, is refused now (before any pose is made), not in
    # every row.
    poses.of(design_boom(base, args.spec)[1])
    with progress(len(items), "sweep", unit="design") as bar:
        summary = write_sweep(
            items, varies, cols, poses, loads, args.output, args.theory, args.scheduler or None,
            on_row=lambda done: bar.update(done - bar.n), limit=limit,
        )  # fmt: skip
    if summary.interrupted:
        print(
            f"boomkit: interrupted: {len(summary.rows)} of {summary.designs} designs written to "
            f"{args.output} (whole rows)",
            file=sys.stderr,
        )
        return 130
    print(
        f"{len(summary.rows)} designs ({summary.refused} refused, their reasons in 'status') × "
        f"{len(loads)} load case(s) in {summary.seconds:.1f} s "
        f"({summary.seconds / max(len(summary.rows), 1):.2f} s a design, its maxima searched) to "
        f"{args.output}",
        file=sys.stderr,
    )
    if args.plots:
        from boomkit.plots import plot_sweep

        figures = plot_sweep(
            list(summary.rows), args.plots, Path(args.spec).stem, args.max_utilisation
        )
        print(f"wrote {len(figures)} figure(s) to {args.plots}", file=sys.stderr)
    return 0
