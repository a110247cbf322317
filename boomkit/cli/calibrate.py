"""``boomkit calibrate``: fit every flexible link's luffing EI to measured deviations."""

from __future__ import annotations

import argparse
import math
import sys
from typing import Any

import numpy as np

from boomkit.boom import load
from boomkit.calibration import (
    ANGLE_SIGMA,
    POSITION_SIGMA,
    calibrate,
    read_measurements,
    read_readings,
    write_calibrated_urdf,
)
from boomkit.cli.common import (
    B,
    add_boom_arguments,
    add_command,
    add_frame_argument,
    add_limits_argument,
    add_sensor_positions,
    add_theory_argument,
    spread,
)
from boomkit.cli.loads import add_load_arguments, load_case
from boomkit.errors import BoomkitError
from boomkit.files import refuse_overwriting_input, to_json

NAME = "calibrate"
EXAMPLES = (
    "examples:\n"
    f"  boomkit calibrate {B} measured.csv -o calibrated.urdf\n"
    f"  boomkit calibrate {B} measured.csv -o calibrated.urdf --density 7000 --json\n"
    f"  boomkit calibrate {B} readings.csv --inclinometers --at 0.33 0.67 1 -o cal.urdf\n"
    f"  boomkit calibrate {B} measured.csv --readings readings.csv -o calibrated.urdf"
)


def add_parser(subparsers: Any) -> None:
    """Add ``calibrate`` to the ``boomkit`` subcommands."""
    parser = add_command(subparsers, NAME, EXAMPLES, cmd_calibrate)
    add_boom_arguments(parser)
    parser.add_argument(
        "measurements",
        help="CSV: joint columns in degrees (joint names or q0…qN), then dx, dy, dz in metres; "
        "with --inclinometers, LINK_gammaJ_deg readings instead",
    )
    parser.add_argument(
        "--inclinometers",
        action="store_true",
        help="the CSV holds inclinometer readings relative to each link's reference sensor "
        "(columns LINK_gamma1_deg … for the --at positions), not endpoint deviations",
    )
    parser.add_argument(
        "--readings",
        metavar="FILE.csv",
        help="an inclinometer CSV to fit together with the endpoint measurements",
    )
    add_sensor_positions(parser)
    parser.add_argument(
        "--position-sigma", type=spread("millimetres"), default=POSITION_SIGMA * 1000, metavar="MM",
        help="standard deviation of an endpoint coordinate [mm] (weighs a combined fit)",
    )  # fmt: skip
    parser.add_argument(
        "--angle-sigma", type=spread("degrees"), default=math.degrees(ANGLE_SIGMA), metavar="DEG",
        help="standard deviation of one inclinometer's reading [deg] (weighs a combined fit)",
    )  # fmt: skip
    parser.add_argument("-o", "--output", required=True, metavar="OUT.urdf", help="calibrated URDF")
    add_frame_argument(parser)
    add_load_arguments(parser)
    parser.add_argument("--json", action="store_true", help="print one JSON object (SI units)")
    add_limits_argument(parser, "take measured poses outside the joint ranges")
    parser.add_argument(
        "--allow-undetermined",
        action="store_true",
        help="write a fit whose poses leave some stiffness undetermined",
    )
    add_theory_argument(parser)


def cmd_calibrate(args: argparse.Namespace) -> int:
    """``boomkit calibrate``: fit luffing EIs to measurements, write a calibrated URDF."""
    refuse_overwriting_input(args.output, args.urdf, args.beams, args.measurements, args.readings)
    if args.inclinometers and args.readings:
        raise BoomkitError(
            "--readings adds inclinometers to endpoint measurements; with --inclinometers the "
            "first CSV is readings already: give one or the other"
        )
    boom = load(args.urdf, args.beams)
    measurements, readings = None, None
    case = load_case(args)
    if args.inclinometers:
        readings = read_readings(args.measurements, boom, args.at, args.allow_outside_limits, case)
    else:
        measurements = read_measurements(args.measurements, boom, args.allow_outside_limits)
        if args.readings:
            readings = read_readings(args.readings, boom, args.at, args.allow_outside_limits, case)
    result = calibrate(
        boom,
        measurements,
        load=case,
        theory=args.theory,
        readings=readings,
        position_sigma=args.position_sigma / 1000.0,
        angle_sigma=math.radians(args.angle_sigma),
    )
    poses = sum(len(x.q) for x in (measurements, readings) if x is not None)
    if result.undetermined and not args.allow_undetermined:
        raise BoomkitError(
            f"the {poses} measured pose(s) do not determine the stiffness of "
            f"{', '.join(result.undetermined)} (condition number {result.condition:.3g}); "
            "measure poses that bend those links differently (extended, folded, at several "
            "θ1), or pass --allow-undetermined to write the fit anyway; nothing was written"
        )
    out = write_calibrated_urdf(boom, result, args.output)
    # Written all the same (the σ may be what is wrong), but said where it cannot be missed.
    for misfit in result.misfits:
        print(f"boomkit: warning: {misfit}", file=sys.stderr)
    if args.json:
        print(to_json({"output": str(out), **result.to_dict()}))
        return 0
    mm = 1000.0
    kinds = []
    if measurements is not None:
        kinds.append(f"{len(measurements.q)} poses of endpoint deviations")
    if readings is not None:
        kinds.append(
            f"{len(readings.q)} poses of inclinometer readings ({len(readings.fractions)} per link)"
        )
    print(f"{' and '.join(kinds)}; wrote {out}")
    print()
    print(f"{'link':<16} {'EI start [N·m²]':>16} {'EI fitted [N·m²]':>17} {'± 1σ':>9}")
    for name, e0, e, s in zip(
        result.links, result.ei_start, result.ei_fit, result.ei_relative_std, strict=True
    ):
        fitted = "rigid" if math.isinf(e) else f"{e:.4g}"
        sigma = "—" if math.isnan(s) else f"{100 * s:.2f} %"
        print(f"{name:<16} {e0:>16.4g} {fitted:>17} {sigma:>9}")
    if measurements is not None:
        print()
        print(f"{'pose':<6} {'residual dx, dy, dz [mm]':>30} {'|r| [mm]':>10}")
        for k, r in enumerate(result.residuals, start=1):
            cells = " ".join(f"{v * mm:>9.3f}" for v in r)
            print(f"{k:<6} {cells:>30} {np.linalg.norm(r) * mm:>10.3f}")
        print(f"RMS residual {result.rms * mm:.3f} mm")
    if readings is not None:
        print()
        worst = np.degrees(np.abs(result.reading_residuals).max())
        print(
            f"reading residuals: RMS {math.degrees(result.reading_rms):.4f}°, largest "
            f"{worst:.4f}° (per reading in the JSON)"
        )
    print(f"condition number {result.condition:.3g}")
    for warning in result.warnings:
        if warning not in result.misfits:
            print(f"warning: {warning}")
    return 0
