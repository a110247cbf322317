"""``boomkit study``: a grid or random set of poses × load cases, to CSV (or Parquet)."""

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
    add_limits_argument,
    add_max_poses_argument,
    add_sensor_positions,
    add_theory_argument,
    seed,
    spread,
)
from boomkit.cli.loads import add_load_arguments, load_case_count, load_cases
from boomkit.compensation import METHODS
from boomkit.errors import BoomkitError
from boomkit.extras import need
from boomkit.files import to_json
from boomkit.sensors import Inclinometers

NAME = "study"
EXAMPLES = (
    "examples:\n"
    f"  boomkit study {B} --grid paper --method paper exact -o grid.csv --plots figures\n"
    f"  boomkit study {B} --grid 'j1=0:90:5,j2=-180:0:10,j3=-49|35' -o grid.csv\n"
    f"  boomkit study {B} --random 100000 --seed 1 --density 7000 19646 -o random.csv"
)


def add_parser(subparsers: Any) -> None:
    """Add ``study`` to the ``boomkit`` subcommands."""
    parser = add_command(subparsers, NAME, EXAMPLES, cmd_study)
    add_boom_arguments(parser)
    poses = parser.add_mutually_exclusive_group(required=True)
    poses.add_argument(
        "--grid",
        metavar="SPEC",
        help="'paper' (the paper's 216 poses) or JOINT=START:STOP:STEP|JOINT=A|B,… in degrees",
    )
    poses.add_argument("--random", type=int, metavar="N", help="N random poses within the ranges")
    parser.add_argument("--seed", type=seed, default=0, metavar="K", help="random seed, ≥ 0")
    add_frame_argument(parser)
    add_load_arguments(parser, many=True)
    parser.add_argument(
        "--method", nargs="+", choices=METHODS, default=["exact"], help="compensation methods"
    )
    parser.add_argument(
        "--sensors",
        action="store_true",
        help="add method ③ (simulated inclinometers) columns for every flexible link",
    )
    add_sensor_positions(parser)
    parser.add_argument(
        "--noise-deg",
        type=spread("degrees", zero=True),
        default=0.0,
        metavar="S",
        help="sensor noise σ [deg]",
    )
    parser.add_argument(
        "-o", "--output", metavar="FILE",
        help="CSV file (default: stdout), or Parquet by its suffix: FILE.parquet",
    )  # fmt: skip
    parser.add_argument(
        "--scheduler", metavar="tcp://HOST:PORT",
        help="run the chunks on a Dask cluster (its scheduler's address) instead of --jobs",
    )  # fmt: skip
    parser.add_argument("--plots", metavar="DIR", help="write figures (PNG) into DIR")
    parser.add_argument(
        "--jobs",
        type=int,
        default=1,
        metavar="N",
        help="worker processes, at most the number of CPUs",
    )
    add_max_poses_argument(parser, "poses × load cases")
    add_limits_argument(parser, "keep poses outside the joint ranges")
    parser.add_argument(
        "--json-summary", action="store_true", help="print a JSON summary on stdout (needs -o)"
    )
    add_theory_argument(parser)


def cmd_study(args: argparse.Namespace) -> int:
    """``boomkit study``: evaluate a pose study, stream its CSV, optionally plot it."""
    import os
    import tempfile
    from pathlib import Path

    from boomkit.study import Study, parse_grid, random_poses, write_study

    boom = load(args.urdf, args.beams)
    if args.jobs < 1:
        raise BoomkitError(f"--jobs must be ≥ 1, got {args.jobs}")
    cpus = os.cpu_count() or 1
    if args.jobs > cpus:
        print(f"boomkit: note: --jobs {args.jobs} capped at the {cpus} CPU(s)", file=sys.stderr)
        args.jobs = cpus
    if args.json_summary and not args.output:
        raise BoomkitError("--json-summary needs -o FILE (the CSV would share stdout)")
    if args.plots:
        need("matplotlib")
        plots = Path(args.plots)
        if plots.exists() and not plots.is_dir():
            raise BoomkitError(f"--plots {plots}: is a file; give a folder for the figures")
        if args.output and Path(args.output).exists() and not Path(args.output).is_file():
            raise BoomkitError(
                f"--plots reads the CSV back: -o {args.output} is not a regular file"
            )
    cases = load_case_count(args)
    per = (cases, f"{cases} load cases") if cases > 1 else (1, "")
    poses = (
        parse_grid(args.grid, boom, args.max_poses, per)
        if args.grid is not None
        else random_poses(boom, args.random, args.seed, args.max_poses, per)
    )
    sensors = None
    if args.sensors:
        sensors = Inclinometers(fractions=tuple(args.at), noise_deg=args.noise_deg)
    loads = load_cases(args)
    study = Study(
        urdf=args.urdf,
        beams=args.beams,
        loads=loads,
        methods=tuple(dict.fromkeys(args.method)),
        frame=args.frame,
        sensors=sensors,
        seed=args.seed,
        theory=args.theory,
        allow_large_deflection=args.allow_large_deflection,
    )
    if args.frame:
        boom.boom_model.frame_id(args.frame)
    target = Path(args.output) if args.output else None
    if target is None and args.plots:
        import atexit
        import shutil

        from boomkit.files import signals_deferred

        # Made and its removal arranged with Ctrl-C held back: in between, it would stay.
        with signals_deferred():
            scratch = tempfile.mkdtemp(prefix="boomkit-study-")
            atexit.register(shutil.rmtree, scratch, True)  # however the command ends
        target = Path(scratch) / "study.csv"
    summary = write_study(
        study,
        poses,
        target,
        jobs=args.jobs,
        scheduler=args.scheduler or None,
        progress=sys.stderr.isatty(),
        allow_outside_limits=args.allow_outside_limits,
    )
    where = summary.output
    if summary.interrupted:
        if summary.cut:
            written = (
                f"{summary.rows} of {summary.total} rows written whole to {where}, and part of "
                "the next chunk (its last line may be cut)"
            )
        else:
            written = (
                f"{summary.rows} of {summary.total} rows written to {where} (a valid "
                f"{summary.kind})"
            )
        print(f"boomkit: interrupted: {written}", file=sys.stderr)
        return 130
    rate = summary.rows / summary.seconds if summary.seconds > 0 else math.inf
    message = (
        f"{summary.rows} rows ({len(loads)} load case(s)) in {summary.seconds:.2f} s "
        f"({rate:.0f} rows/s) to {where}; {summary.skipped} pose(s) outside the joint limits "
        f"skipped; {summary.limited} row(s) with a joint clamped"
    )
    if summary.refused:
        message += (
            f"; {summary.refused} pose(s) left out, deflecting beyond a quarter of the boom's "
            "length (a unit slip? --allow-large-deflection keeps them)"
        )
    if summary.dead_centre:
        message += (
            f"; {summary.dead_centre} pose(s) with a cylinder at dead centre or beyond its "
            "reach left out (no force holds the joint there)"
        )
    if summary.inaccurate:
        message += f"; {summary.inaccurate} row(s) beyond the accuracy of {args.theory} statics"
    if summary.residuals:
        # A clamped pose's residual is where the boom cannot go, not the method's error.
        message += "; largest residual: " + ", ".join(r.describe() for r in summary.residuals)
    print(message, file=sys.stderr)
    if summary.maximum_note:
        print(summary.maximum_note, file=sys.stderr)
    figures = []
    if args.plots and target is not None:
        import time

        from boomkit.plots import plot_study

        flexible = [(f.name, f.joint_id - 1) for f in boom.flex_links]
        started = time.perf_counter()
        figures = plot_study(
            target, args.plots, boom.urdf_path.stem, list(boom.joint_names), flexible
        )
        print(
            f"wrote {len(figures)} figure(s) to {args.plots} in "
            f"{time.perf_counter() - started:.2f} s",
            file=sys.stderr,
        )
    if args.json_summary:
        print(
            to_json(
                {
                    "output": where,
                    "rows": summary.rows,
                    "load_cases": len(loads),
                    "skipped_outside_limits": summary.skipped,
                    "limited_rows": summary.limited,
                    "theory": args.theory,
                    "refused_implausible": summary.refused,
                    "refused_dead_centre": summary.dead_centre,
                    "rows_beyond_accuracy": summary.inaccurate,
                    "max_residual": {r.method: r.to_dict() for r in summary.residuals},
                    "seconds": summary.seconds,
                    "rows_per_second": rate,
                    "figures": [str(f) for f in figures],
                },
            )
        )
    return 0
