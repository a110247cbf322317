"""``boomkit sensors``: compensation angles from simulated inclinometers, methods ①②③."""

from __future__ import annotations

import argparse
import math
from typing import Any

from boomkit.boom import load
from boomkit.cli.common import (
    B,
    add_boom_arguments,
    add_command,
    add_limits_argument,
    add_pose_arguments,
    add_sensor_positions,
    add_theory_argument,
    joint_values,
    number,
    seed,
    spread,
    warn_accuracy,
)
from boomkit.cli.loads import add_load_arguments, load_case
from boomkit.errors import BoomkitError
from boomkit.files import to_json
from boomkit.sensors import Inclinometers, report

NAME = "sensors"
EXAMPLES = (
    "examples:\n"
    f"  boomkit sensors {B} --q 0 5 -5 35\n"
    f"  boomkit sensors {B} --q 0 5 -5 35 --noise-deg 0.01 --trials 200 --seed 0"
)

#: The rows of the table: each method's attribute of :class:`boomkit.sensors.LinkEstimate`.
SENSOR_METHODS = (
    ("laser", "① w/L (laser)"),
    ("eq24", "② eq. (24)"),
    ("eq24_paper", "② eq. (24), paper's τ"),
    ("tip_angle", "② Δθ ≈ γ"),
    ("fit", "③ slope fit"),
)


def offset(text: str) -> float:
    """``--bias-deg``: a finite angle [deg], either sign (a sensor is mounted off either way)."""
    value = number(text)
    if not math.isfinite(value):
        raise argparse.ArgumentTypeError(
            f"'{text}' is no mounting offset: give a finite number of degrees, either sign"
        )
    return value


def add_parser(subparsers: Any) -> None:
    """Add ``sensors`` to the ``boomkit`` subcommands."""
    parser = add_command(subparsers, NAME, EXAMPLES, cmd_sensors)
    add_boom_arguments(parser)
    add_pose_arguments(parser)
    add_load_arguments(parser)
    add_limits_argument(parser, "evaluate poses outside joint ranges")
    add_sensor_positions(parser)
    parser.add_argument(
        "--noise-deg",
        type=spread("degrees", zero=True),
        default=0.0,
        metavar="S",
        help="reading noise σ [deg]",
    )
    parser.add_argument(
        "--bias-deg",
        type=offset,
        default=0.0,
        metavar="B",
        help="mounting offset of each sensor relative to its link's reference sensor [deg], "
        "either sign",
    )
    parser.add_argument(
        "--trials", type=int, default=200, metavar="N", help="Monte Carlo trials with noise"
    )
    parser.add_argument("--seed", type=seed, default=0, metavar="K", help="random seed (≥ 0)")
    parser.add_argument(
        "--method",
        choices=("exact", "paper"),
        default="exact",
        help="compensation fed by the sensors in the Monte Carlo",
    )
    parser.add_argument("--json", action="store_true", help="print one JSON object (SI units)")
    add_theory_argument(parser)


def cmd_sensors(args: argparse.Namespace) -> int:
    """``boomkit sensors``: compensation angles from inclinometers, and a noise Monte Carlo."""
    boom = load(args.urdf, args.beams)
    case = load_case(args)
    q = joint_values(boom, args)
    if args.trials < 1:
        raise BoomkitError(f"--trials must be ≥ 1, got {args.trials}")
    layout = Inclinometers(
        fractions=tuple(args.at), noise_deg=args.noise_deg, bias_deg=args.bias_deg
    )
    result = report(
        boom, q, layout, args.trials, args.seed, args.method, case, args.frame, args.theory,
        allow_large_deflection=args.allow_large_deflection,
    )  # fmt: skip
    warn_accuracy(result.state)
    if args.json:
        print(to_json(result.to_dict()))
        return 0
    mm = 1000.0
    estimates = result.estimates
    fr = ", ".join(f"{f:g}" for f in layout.fractions)
    print(
        f"{boom.urdf_path.name}: inclinometers at ({fr}) of each span and a reference at its "
        f"joint; bias {args.bias_deg:g}°"
    )
    print("compensation angle Δθ [°] per link, and error rate (actual − calculated)/actual:")
    print()
    header = f"{'method':<24}" + "".join(f"{e.link:>22}" for e in estimates)
    print(header)
    print(
        f"{'model −v(L)/L (actual)':<24}"
        + "".join(f"{math.degrees(e.model):>22.5f}" for e in estimates)
    )
    for key, label in SENSOR_METHODS:
        cells = "".join(
            f"{math.degrees(getattr(e, key)):>12.5f} ({100 * e.error_rate(key):>6.2f} %)"
            for e in estimates
        )
        print(f"{label:<24}" + cells)
    print()
    print(
        f"deviation {result.state.deviation * mm:.1f} mm; residual after model-based "
        f"'{args.method}' compensation {result.compensation.residual * mm:.4f} mm"
    )
    if result.monte_carlo is not None:
        mc: dict[str, Any] = result.monte_carlo.to_dict()
        print(
            f"with σ = {args.noise_deg:g}° noise, sensor-based '{args.method}' compensation over "
            f"{args.trials} trials (seed {args.seed}): residual mean "
            f"{mc['mean'] * mm:.2f} mm, 95th percentile {mc['p95'] * mm:.2f} mm, "
            f"max {mc['max'] * mm:.2f} mm"
        )
    return 0
