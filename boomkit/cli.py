"""Command line: ``boomkit`` and its subcommands (``info``, ``pose``, ``reach``, ``path`` …).

A thin layer over the Python API: every subcommand parses its options, calls
:mod:`boomkit`, and formats the result. Bad input of any kind ends in one line on
stderr and exit status 2.
"""

from __future__ import annotations

import argparse
import contextlib
import math
import sys
from collections.abc import Sequence
from typing import Any

import numpy as np

from boomkit.boom import Boom, load
from boomkit.calibration import (
    ANGLE_SIGMA,
    POSITION_SIGMA,
    calibrate,
    read_measurements,
    read_readings,
    write_calibrated_urdf,
)
from boomkit.compensation import METHODS, Compensation, compensate
from boomkit.errors import BoomkitError, PoseError
from boomkit.extras import need
from boomkit.files import check_writable, refuse_overwriting_input, to_json, write_atomically
from boomkit.model import Load
from boomkit.numbers import NEGATIVE, decimal
from boomkit.sensors import Inclinometers, SensorSource, estimate, read
from boomkit.sensors import monte_carlo as run_monte_carlo
from boomkit.states import DEFAULT_THEORY, THEORIES, PoseState
from boomkit.study import MAX_POSES

__all__ = ["get_argument_parser", "main"]


class _Parser(argparse.ArgumentParser):
    """Argument parser whose usage errors are one line and exit status 2.

    Negative numbers in e-notation (``--tip-force 0 0 -1e7``) are values, not options.
    """

    def __init__(self, *args: Any, **kwargs: Any) -> None:
        super().__init__(*args, **kwargs)
        self._negative_number_matcher = NEGATIVE

    def error(self, message: str) -> None:  # type: ignore[override]
        """Print one line naming the problem and exit with status 2."""
        self.exit(2, f"{self.prog}: error: {message} (see '{self.prog} --help')\n")


def number(text: str) -> float:
    """A command-line number in decimal notation (``1_0`` is not ten)."""
    try:
        return decimal(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"invalid number: '{text}'") from None


def seed(text: str) -> int:
    """A random seed: a whole number ≥ 0."""
    try:
        value = int(text)
    except ValueError:
        value = -1
    if value < 0:
        raise argparse.ArgumentTypeError(f"invalid seed: '{text}' (give a whole number ≥ 0)")
    return value


def _add_boom_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("urdf", help="boom URDF file")
    parser.add_argument(
        "--beams", metavar="FILE", help="TOML side file of beam properties keyed by link name"
    )


def _add_load_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "--density",
        type=number,
        metavar="KG_M3",
        help="equivalent density of every flexible link [kg/m³] (mass = density × A × L)",
    )
    parser.add_argument(
        "--payload", type=number, default=0.0, metavar="KG", help="point mass at the endpoint [kg]"
    )
    parser.add_argument(
        "--line-mass",
        type=number,
        default=0.0,
        metavar="KG_PER_M",
        help="mass added along every flexible link [kg/m], e.g. concrete in the pipeline",
    )
    parser.add_argument("--frame", metavar="NAME", help="endpoint frame (default: the boom's tip)")
    _add_external_arguments(parser)


def _add_external_arguments(parser: argparse.ArgumentParser) -> None:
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


def _add_sensor_positions(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "--at",
        nargs="+",
        type=number,
        metavar="FRACTION",
        default=list(Inclinometers().fractions),
        help="inclinometer positions as fractions of each link's span (default: 1/3 2/3 1)",
    )


def _add_pose_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "--q",
        nargs="+",
        type=number,
        required=True,
        metavar="Q",
        help="one value per joint, in degrees (metres for prismatic joints)",
    )
    parser.add_argument("--rad", action="store_true", help="angles of --q are in radians")
    _add_load_arguments(parser)
    parser.add_argument(
        "--allow-outside-limits", action="store_true", help="evaluate poses outside joint ranges"
    )


def _add_target_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "--pitch", type=number, metavar="DEG",
        help="also the last link's inclination above the horizontal [deg] (how the end hose "
        "hangs); for path, it replaces a pitch column of the waypoints",
    )  # fmt: skip
    parser.add_argument(
        "--from", dest="q_from", nargs="+", type=number, metavar="Q",
        help="reference pose of the redundancy rule (the answer nearest to it), one value per "
        "joint in degrees (metres for prismatic joints); default: the middle of every range",
    )  # fmt: skip
    parser.add_argument("--rad", action="store_true", help="--from and --pitch are in radians")
    _add_load_arguments(parser)
    _add_theory_argument(parser)


def _add_theory_argument(parser: argparse.ArgumentParser, large: bool = True) -> None:
    parser.add_argument(
        "--theory",
        choices=THEORIES,
        default=DEFAULT_THEORY,
        help="statics: 'linear' (loads on the rigid geometry, the paper's) or "
        "'second-order' (equilibrium on the bent boom); default %(default)s",
    )
    if not large:
        return
    parser.add_argument(
        "--allow-large-deflection",
        action="store_true",
        help="compute deflections beyond a quarter of the boom's length instead of refusing "
        "them as a likely unit slip",
    )


#: Longest error line printed [characters]: a message quoting a megabyte of input is cut.
MAX_MESSAGE = 600


def _pose_and_command(
    boom: Boom,
    args: argparse.Namespace,
    q: np.ndarray,
    load_case: Load,
    source: SensorSource | None = None,
) -> tuple[PoseState, Compensation]:
    """The pose state and its compensation as the command's options ask (warnings shown)."""
    state = boom.pose(
        q,
        load=load_case,
        frame=args.frame,
        allow_outside_limits=True,
        theory=args.theory,
        allow_large_deflection=args.allow_large_deflection,
    )
    _warn_accuracy(state)
    comp = compensate(
        boom,
        q,
        args.method,
        load_case,
        args.frame,
        source=source,
        allow_outside_limits=True,
        theory=args.theory,
        allow_large_deflection=args.allow_large_deflection,
    )
    return state, comp


def _warn_accuracy(state: PoseState) -> None:
    """Each of a pose's accuracy warnings as one line on stderr."""
    for line in state.warnings:
        print(f"boomkit: warning: {line}", file=sys.stderr)


def _load_case(args: argparse.Namespace) -> Load:
    return Load(
        density=args.density,
        payload=args.payload,
        line_mass=args.line_mass,
        wind_pressure=args.wind_pressure,
        wind_direction=tuple(args.wind_direction),
        tip_force=tuple(args.tip_force),
    )


def _joint_values(
    boom: Boom,
    args: argparse.Namespace,
    values: Sequence[float] | None = None,
    option: str = "--q",
) -> np.ndarray:
    given = np.asarray(args.q if values is None else values, dtype=float)
    if given.size != len(boom.joint_names):
        raise PoseError(
            f"{option} needs {len(boom.joint_names)} values ({', '.join(boom.joint_names)}), "
            f"got {given.size}"
        )
    if not args.rad:
        given = np.where(_angular(boom), np.radians(given), given)
    return boom.check_q(given, getattr(args, "allow_outside_limits", False))


class _HelpFormatter(argparse.ArgumentDefaultsHelpFormatter, argparse.RawDescriptionHelpFormatter):
    """Help that shows every default and keeps the examples' lines as written."""


B = "urdf/boom_24m_3r.urdf"
#: Worked examples closing each subcommand's --help.
EXAMPLES = {
    "info": f"examples:\n  boomkit info {B}\n  boomkit info {B} --json",
    "pose": (
        "examples:\n"
        f"  boomkit pose {B} --q 0 5 -5 35\n"
        f"  boomkit pose {B} --q 0 5 -5 35 --payload 200 --line-mass 29.5 --json\n"
        f"  boomkit pose {B} --q 0 53 -5 35 --density 19646 --theory second-order"
    ),
    "sensors": (
        "examples:\n"
        f"  boomkit sensors {B} --q 0 5 -5 35\n"
        f"  boomkit sensors {B} --q 0 5 -5 35 --noise-deg 0.01 --trials 200 --seed 0"
    ),
    "view": (
        "examples:\n"
        f"  boomkit view {B} --q 0 5 -5 35\n"
        f"  boomkit view {B} --q 0 5 -5 35 --q 0 53 -73 -49 --html poses.html\n"
        f"  boomkit view {B} --q 0 5 -5 35 --method none --exaggerate 1\n"
        f"  boomkit view {B} --path trajectory.csv --html path.html"
    ),
    "study": (
        "examples:\n"
        f"  boomkit study {B} --grid paper --method paper exact -o grid.csv --plots figures\n"
        f"  boomkit study {B} --grid 'j1=0:90:5,j2=-180:0:10,j3=-49|35' -o grid.csv\n"
        f"  boomkit study {B} --random 100000 --seed 1 --density 7000 19646 -o random.csv"
    ),
    "reach": (
        "examples:\n"
        f"  boomkit reach {B} --target 15 0 8\n"
        f"  boomkit reach {B} --target 15 0 8 --pitch -60 --line-mass 29.5 --json\n"
        f"  boomkit reach {B} --target 15 0 8 --from 0 60 -40 -80"
    ),
    "path": (
        "examples:\n"
        f"  boomkit path {B} --waypoints slab.csv --step 0.1 -o trajectory.csv\n"
        f"  boomkit path {B} --waypoints slab.csv --pitch -90 --line-mass 29.5 -o traj.csv"
    ),
    "sweep": (
        "examples:\n"
        "  boomkit sweep urdf/specs/boom_36m_4r.toml --vary section.1.box.height=0.9:1.3:0.1 "
        "--vary section.2.box.flange=0.010:0.016:0.002 --random 2000 -o designs.csv --plots figs\n"
        "  boomkit sweep my_boom.toml --vary end_hose.mass=0|120|240 --grid 'j1=0:90:10' "
        "--density 9000 --scheduler tcp://10.0.0.5:8786 -o designs.csv"
    ),
    "make-urdf": (
        "examples:\n"
        "  boomkit make-urdf urdf/specs/boom_36m_4r.toml -o boom_36m.urdf\n"
        "  boomkit make-urdf my_boom.toml -o my_boom.urdf && boomkit info my_boom.urdf"
    ),
    "calibrate": (
        "examples:\n"
        f"  boomkit calibrate {B} measured.csv -o calibrated.urdf\n"
        f"  boomkit calibrate {B} measured.csv -o calibrated.urdf --density 7000 --json\n"
        f"  boomkit calibrate {B} readings.csv --inclinometers --at 0.33 0.67 1 -o cal.urdf\n"
        f"  boomkit calibrate {B} measured.csv --readings readings.csv -o calibrated.urdf"
    ),
}


def _version() -> str:
    """The installed boomkit's version (``unknown`` when run from a bare checkout)."""
    import importlib.metadata

    try:
        return importlib.metadata.version("boomkit")
    except importlib.metadata.PackageNotFoundError:
        return "unknown"


def get_argument_parser() -> argparse.ArgumentParser:
    """The ``boomkit`` argument parser with its subcommands."""
    parser = _Parser(
        prog="boomkit",
        description="Static deflection of booms with long flexible links, from URDF.",
    )
    parser.add_argument("--version", action="version", version=f"boomkit {_version()}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", required=True)

    info = sub.add_parser("info", help="joints, links, masses and beam properties of a boom")
    _add_boom_arguments(info)
    info.add_argument("--json", action="store_true", help="print one JSON object (SI units)")
    info.set_defaults(func=cmd_info)

    pose = sub.add_parser("pose", help="rigid, deflected and compensated endpoint at one pose")
    _add_boom_arguments(pose)
    _add_pose_arguments(pose)
    pose.add_argument(
        "--method",
        choices=METHODS,
        default="exact",
        help="compensation method (default: exact)",
    )
    pose.add_argument(
        "--from-sensors",
        action="store_true",
        help="compensate from simulated inclinometers (method ③) instead of the model",
    )
    _add_sensor_positions(pose)
    pose.add_argument("--json", action="store_true", help="print one JSON object (SI units)")
    _add_theory_argument(pose)
    pose.set_defaults(func=cmd_pose)

    sensors = sub.add_parser(
        "sensors", help="compensation angles from simulated inclinometers, methods ①②③"
    )
    _add_boom_arguments(sensors)
    _add_pose_arguments(sensors)
    _add_sensor_positions(sensors)
    sensors.add_argument(
        "--noise-deg", type=number, default=0.0, metavar="S", help="reading noise σ [deg]"
    )
    sensors.add_argument(
        "--bias-deg",
        type=number,
        default=0.0,
        metavar="B",
        help="mounting offset of each sensor relative to its link's reference sensor [deg]",
    )
    sensors.add_argument(
        "--trials", type=int, default=200, metavar="N", help="Monte Carlo trials with noise"
    )
    sensors.add_argument("--seed", type=seed, default=0, metavar="K", help="random seed (≥ 0)")
    sensors.add_argument(
        "--method",
        choices=("exact", "paper"),
        default="exact",
        help="compensation fed by the sensors in the Monte Carlo (default: exact)",
    )
    sensors.add_argument("--json", action="store_true", help="print one JSON object (SI units)")
    _add_theory_argument(sensors)
    sensors.set_defaults(func=cmd_sensors)

    view = sub.add_parser(
        "view", help="rigid, deflected and compensated boom in a browser (meshcat)"
    )
    _add_boom_arguments(view)
    shown = view.add_mutually_exclusive_group(required=True)
    shown.add_argument(
        "--q",
        nargs="+",
        type=number,
        action="append",
        metavar="Q",
        help="one value per joint (degrees); repeat --q for an animation, one keyframe per pose",
    )
    shown.add_argument(
        "--path",
        dest="trajectory",
        metavar="TRAJ.csv",
        help="animate a trajectory written by `boomkit path` (give the same load options), "
        "its target polyline drawn",
    )
    view.add_argument("--rad", action="store_true", help="angles of --q are in radians")
    _add_load_arguments(view)
    view.add_argument(
        "--allow-outside-limits", action="store_true", help="draw poses outside joint ranges"
    )
    view.add_argument(
        "--method", choices=METHODS, default="exact", help="compensation drawn (default: exact)"
    )
    view.add_argument(
        "--exaggerate",
        type=number,
        default=20.0,
        metavar="K",
        help="display factor for every displacement from the rigid shape (default 20; 1 = true)",
    )
    view.add_argument(
        "--view",
        dest="camera",
        choices=("auto", "side", "front", "top"),
        default="auto",
        help="camera square to the boom's plane (side: sag shows), in it beyond the tip "
        "(front) or above (top): sideways deflection such as wind shows from the front and "
        "above; auto (default) picks the one in which the endpoint's deviation looks longest",
    )
    view.add_argument("--html", metavar="FILE", help="write a self-contained HTML file and exit")
    view.add_argument(
        "--png",
        metavar="FILE",
        help="render the scene in headless Chromium and write the picture (PNG), then exit",
    )
    view.add_argument(
        "--package-dir",
        action="append",
        default=[],
        metavar="DIR",
        help="folder where package:// meshes are found (repeatable)",
    )
    view.add_argument("--no-browser", action="store_true", help="do not open a web browser")
    _add_theory_argument(view)
    view.set_defaults(func=cmd_view)

    study = sub.add_parser("study", help="a grid or random set of poses × load cases, to CSV")
    _add_boom_arguments(study)
    poses = study.add_mutually_exclusive_group(required=True)
    poses.add_argument(
        "--grid",
        metavar="SPEC",
        help="'paper' (the paper's 216 poses) or JOINT=START:STOP:STEP|JOINT=A|B,… in degrees",
    )
    poses.add_argument("--random", type=int, metavar="N", help="N random poses within the ranges")
    study.add_argument(
        "--seed", type=seed, default=0, metavar="K", help="random seed, ≥ 0 (default 0)"
    )
    study.add_argument(
        "--density", type=number, nargs="+", metavar="KG_M3", help="equivalent densities [kg/m³]"
    )
    study.add_argument("--payload", type=number, nargs="+", metavar="KG", help="payloads [kg]")
    study.add_argument(
        "--line-mass", type=number, default=0.0, metavar="KG_PER_M", help="line mass [kg/m]"
    )
    study.add_argument("--frame", metavar="NAME", help="endpoint frame (default: the boom's tip)")
    _add_external_arguments(study)
    study.add_argument(
        "--method", nargs="+", choices=METHODS, default=["exact"], help="compensation methods"
    )
    study.add_argument(
        "--sensors",
        action="store_true",
        help="add method ③ (simulated inclinometers) columns for every flexible link",
    )
    _add_sensor_positions(study)
    study.add_argument(
        "--noise-deg", type=number, default=0.0, metavar="S", help="sensor noise σ [deg]"
    )
    study.add_argument(
        "-o", "--output", metavar="FILE",
        help="CSV file (default: stdout), or Parquet by its suffix: FILE.parquet",
    )  # fmt: skip
    study.add_argument(
        "--scheduler", metavar="tcp://HOST:PORT",
        help="run the chunks on a Dask cluster (its scheduler's address) instead of --jobs",
    )  # fmt: skip
    study.add_argument("--plots", metavar="DIR", help="write figures (PNG) into DIR")
    study.add_argument(
        "--jobs",
        type=int,
        default=1,
        metavar="N",
        help="worker processes (default 1; at most the number of CPUs)",
    )
    study.add_argument(
        "--max-poses",
        type=int,
        default=MAX_POSES,
        metavar="N",
        help=f"refuse studies of more poses × load cases than this (default {MAX_POSES:,})",
    )
    study.add_argument(
        "--allow-outside-limits", action="store_true", help="keep poses outside the joint ranges"
    )
    study.add_argument(
        "--json-summary", action="store_true", help="print a JSON summary on stdout (needs -o)"
    )
    _add_theory_argument(study)
    study.set_defaults(func=cmd_study)

    reach = sub.add_parser(
        "reach", help="joint commands that put the deflected endpoint on a target point"
    )
    _add_boom_arguments(reach)
    reach.add_argument(
        "--target", nargs=3, type=number, required=True, metavar=("X", "Y", "Z"),
        help="endpoint target in the base frame [m]",
    )  # fmt: skip
    _add_target_arguments(reach)
    reach.add_argument("--json", action="store_true", help="print one JSON object (SI units)")
    reach.set_defaults(func=cmd_reach)

    path = sub.add_parser(
        "path", help="a joint trajectory whose deflected endpoint follows a polyline, to CSV"
    )
    _add_boom_arguments(path)
    path.add_argument(
        "--waypoints", required=True, metavar="FILE.csv",
        help="CSV of the polyline: columns x, y, z [m], optionally pitch [deg]",
    )  # fmt: skip
    path.add_argument(
        "--step", type=number, default=0.1, metavar="M",
        help="largest distance between samples along the polyline [m]",
    )  # fmt: skip
    path.add_argument(
        "--max-joint-step", type=number, default=5.0, metavar="DEG",
        help="stop where a joint would move more than this between samples [deg]",
    )  # fmt: skip
    _add_target_arguments(path)
    path.add_argument("-o", "--output", required=True, metavar="FILE.csv", help="trajectory CSV")
    path.set_defaults(func=cmd_path)

    sw = sub.add_parser(
        "sweep", help="many booms from one spec (varied keys), each studied, one row per design"
    )
    sw.add_argument("spec", help="boom spec (TOML), as for make-urdf")
    sw.add_argument(
        "--vary", action="append", required=True, metavar="KEY=START:STOP:STEP",
        help="a spec key and its values (inclusive range, or A|B|C); sections count from 1, "
        "e.g. section.1.box.height=0.9:1.3:0.1; repeat for every combination",
    )  # fmt: skip
    sweep_poses = sw.add_mutually_exclusive_group(required=True)
    sweep_poses.add_argument(
        "--grid", metavar="SPEC", help="JOINT=START:STOP:STEP|A|B,… in degrees (as study's)"
    )
    sweep_poses.add_argument(
        "--random", type=int, metavar="N", help="N random poses within each design's ranges"
    )
    sw.add_argument("--seed", type=seed, default=0, metavar="K", help="random seed, ≥ 0")
    sw.add_argument(
        "--density", type=number, nargs="+", metavar="KG_M3", help="equivalent densities [kg/m³]"
    )
    sw.add_argument("--payload", type=number, nargs="+", metavar="KG", help="payloads [kg]")
    sw.add_argument(
        "--line-mass", type=number, default=0.0, metavar="KG_PER_M", help="line mass [kg/m]"
    )
    sw.add_argument(
        "--scheduler", metavar="tcp://HOST:PORT", help="run the designs on a Dask cluster"
    )
    sw.add_argument("-o", "--output", required=True, metavar="FILE.csv", help="one row per design")
    sw.add_argument("--plots", metavar="DIR", help="draw mass against largest deviation into DIR")
    _add_theory_argument(sw, large=False)
    sw.set_defaults(func=cmd_sweep)

    make = sub.add_parser("make-urdf", help="a boom URDF with <beam> elements from a TOML spec")
    make.add_argument("spec", help="boom spec (TOML): slewing joint, sections, end hose")
    make.add_argument("-o", "--output", required=True, metavar="OUT.urdf", help="URDF to write")
    make.set_defaults(func=cmd_make_urdf)

    cal = sub.add_parser(
        "calibrate", help="fit every flexible link's luffing EI to measured deviations"
    )
    _add_boom_arguments(cal)
    cal.add_argument(
        "measurements",
        help="CSV: joint columns in degrees (joint names or q0…qN), then dx, dy, dz in metres; "
        "with --inclinometers, LINK_gammaJ_deg readings instead",
    )
    cal.add_argument(
        "--inclinometers",
        action="store_true",
        help="the CSV holds inclinometer readings relative to each link's reference sensor "
        "(columns LINK_gamma1_deg … for the --at positions), not endpoint deviations",
    )
    cal.add_argument(
        "--readings",
        metavar="FILE.csv",
        help="an inclinometer CSV to fit together with the endpoint measurements",
    )
    _add_sensor_positions(cal)
    cal.add_argument(
        "--position-sigma", type=number, default=POSITION_SIGMA * 1000, metavar="MM",
        help="standard deviation of an endpoint coordinate [mm] (weighs a combined fit)",
    )  # fmt: skip
    cal.add_argument(
        "--angle-sigma", type=number, default=math.degrees(ANGLE_SIGMA), metavar="DEG",
        help="standard deviation of one inclinometer's reading [deg] (weighs a combined fit)",
    )  # fmt: skip
    cal.add_argument("-o", "--output", required=True, metavar="OUT.urdf", help="calibrated URDF")
    _add_load_arguments(cal)
    cal.add_argument("--json", action="store_true", help="print one JSON object (SI units)")
    cal.add_argument(
        "--allow-outside-limits",
        action="store_true",
        help="take measured poses outside the joint ranges",
    )
    cal.add_argument(
        "--allow-undetermined",
        action="store_true",
        help="write a fit whose poses leave some stiffness undetermined",
    )
    _add_theory_argument(cal)
    cal.set_defaults(func=cmd_calibrate)
    for name, subparser in sub.choices.items():
        subparser.formatter_class = _HelpFormatter
        subparser.epilog = EXAMPLES[name]
    return parser


def _angular(boom: Boom) -> np.ndarray:
    """Which joints of q are angles (revolute, continuous) rather than lengths."""
    return ~boom.boom_model.prismatic


def _to_user(boom: Boom, values: np.ndarray) -> list[str]:
    ang = _angular(boom)
    return [
        f"{math.degrees(v):.3f}°" if a else f"{v:.4f} m" for v, a in zip(values, ang, strict=True)
    ]


def cmd_info(args: argparse.Namespace) -> int:
    """``boomkit info``: print the boom's joints, links and beam properties."""
    boom = load(args.urdf, args.beams)
    bm = boom.boom_model
    flex = {f.name: f for f in boom.flex_links}
    joint_rows: list[dict[str, Any]] = [
        {
            "name": n,
            "type": kind,
            "lower": float(lo),
            "upper": float(hi),
            "axis": [float(x) for x in ax],
        }
        for n, kind, lo, hi, ax in zip(
            boom.joint_names, bm.joint_types, boom.lower, boom.upper, bm.joint_axes, strict=True
        )
    ]
    link_rows: list[dict[str, Any]] = []
    for name in bm.link_names:
        row: dict[str, Any] = {"name": name, "mass": boom.link_mass(name)}
        if name in flex:
            f = flex[name]
            spec = f.spec
            row.update(
                {
                    "joint": f.joint_name,
                    "length": f.length,
                    "tip": f.tip_name,
                    "beam": {
                        "EI": spec.EI,
                        "EI_lateral": spec.EI_lateral,
                        "EA": None if math.isinf(spec.EA) else spec.EA,
                        "GJ": None if math.isinf(spec.GJ) else spec.GJ,
                        "A": spec.A,
                        "source": spec.source,
                    },
                }
            )
        link_rows.append(row)
    if args.json:
        print(
            to_json(
                {
                    "urdf": str(bm.path),
                    "joints": joint_rows,
                    "links": link_rows,
                    "total_mass": boom.total_mass,
                    "default_frame": boom.default_frame,
                },
            )
        )
        return 0
    print(f"{bm.path}: {bm.name}, {len(joint_rows)} joints, {len(flex)} flexible links")
    print()
    print(f"{'joint':<24} {'type':<10} {'lower':>12} {'upper':>12}")
    for r in joint_rows:
        if r["type"] == "prismatic":
            lo, hi = f"{r['lower']:.4f} m", f"{r['upper']:.4f} m"
        else:
            lo = "-inf" if math.isinf(r["lower"]) else f"{math.degrees(r['lower']):.2f}°"
            hi = "inf" if math.isinf(r["upper"]) else f"{math.degrees(r['upper']):.2f}°"
        print(f"{r['name']:<24} {r['type']:<10} {lo:>12} {hi:>12}")
    print()
    print(
        f"{'link':<24} {'mass [kg]':>10} {'L [m]':>8} {'EI [N·m²]':>10} {'EI_lat':>10} "
        f"{'EA [N]':>10} {'A [m²]':>9}"
    )
    for r in link_rows:
        beam = r.get("beam")
        if beam is None:
            print(f"{r['name']:<24} {r['mass']:>10.2f} {'rigid':>8}")
            continue

        def fmt(v: object) -> str:
            return "—" if v is None else f"{v:.3g}"

        print(
            f"{r['name']:<24} {r['mass']:>10.2f} {r['length']:>8.3f} {beam['EI']:>10.3g} "
            f"{beam['EI_lateral']:>10.3g} {fmt(beam['EA']):>10} {fmt(beam['A']):>9}"
        )
    print()
    print(f"total mass {boom.total_mass:.2f} kg; endpoint frame '{boom.default_frame}'")
    return 0


def cmd_pose(args: argparse.Namespace) -> int:
    """``boomkit pose``: rigid, deflected and compensated endpoint, torques."""
    boom = load(args.urdf, args.beams)
    load_case = _load_case(args)
    q = _joint_values(boom, args)
    source = None
    if args.from_sensors:
        source = SensorSource(Inclinometers(fractions=tuple(args.at)))
    state, comp = _pose_and_command(boom, args, q, load_case, source)
    if args.json:
        data = state.to_dict()
        data["endpoint"]["compensated"] = comp.endpoint_compensated.tolist()  # type: ignore[index]
        data["compensation"] = comp.to_dict()
        print(to_json(data))
        return 0
    mm = 1000.0
    print(f"{boom.urdf_path.name}: frame '{state.frame}'", end="")
    density = "URDF masses" if args.density is None else f"density {args.density:g} kg/m³"
    print(
        f"; {density}, payload {args.payload:g} kg, line mass added {args.line_mass:g} kg/m "
        "(beyond the masses the URDF holds)"
    )
    if state.theory == "second-order":
        print(f"second-order statics (equilibrium on the bent boom, {state.iterations} iterations)")
    else:
        print("linear statics (loads on the rigid geometry)")
    print(
        "q: "
        + ", ".join(f"{n} {v}" for n, v in zip(boom.joint_names, _to_user(boom, q), strict=True))
    )
    print()
    print(f"{'':<22} {'x [mm]':>11} {'y [mm]':>11} {'z [mm]':>11}")
    for label, vec in (
        ("rigid endpoint", state.endpoint_rigid),
        ("deflected endpoint", state.endpoint_deflected),
        ("deflected − rigid", state.deviation_vector),
        ("compensated endpoint", comp.endpoint_compensated),
    ):
        print(f"{label:<22} " + " ".join(f"{v * mm:>11.1f}" for v in vec))
    print(f"{'deviation':<22} {state.deviation * mm:>11.1f} mm")
    where = "inclinometers" if args.from_sensors else "model"
    print(
        f"{'residual':<22} {comp.residual * mm:>11.4f} mm after '{comp.method}' compensation "
        f"(from the {where}; {comp.iterations} iteration(s))"
    )
    if comp.limited:
        print(f"{'':<22} clamped to their range: {', '.join(comp.limited)}")
    if comp.method == "exact" and not comp.orientation_task:
        print(
            f"{'':<22} position only: the {len(boom.joint_names)} joints are all the position "
            "needs, and leave no freedom for the orientation"
        )
    if comp.unmet:
        print(
            f"{'':<22} not met: {', '.join(comp.unmet)} "
            f"(orientation off by {math.degrees(comp.orientation_residual):.4f}°)"
        )
    print()
    print(
        f"{'link':<16} {'L [m]':>7} {'tip dx [mm]':>12} {'tip dy [mm]':>12} {'tip dz [mm]':>12} "
        f"{'own rot [°]':>12}"
    )
    for link in state.links:
        d = link.tip_deflection * mm
        print(
            f"{link.name:<16} {link.length:>7.3f} {d[0]:>12.1f} {d[1]:>12.1f} {d[2]:>12.1f} "
            f"{math.degrees(link.tip_rotation):>12.4f}"
        )
    print()
    # What a controller is given: the commanded angle, and the change in millidegrees
    # (the JSON keeps radians).
    print(f"{'joint':<16} {'gravity torque [kN·m]':>22} {'commanded':>12} {'change':>14}")
    for name, tau, q_c, dq, ang in zip(
        state.joint_names,
        state.gravity_torque,
        comp.q_command,
        comp.dq,
        _angular(boom),
        strict=True,
    ):
        if ang:
            command, change = f"{math.degrees(q_c):.4f}°", f"{1000 * math.degrees(dq):.2f} mdeg"
        else:
            command, change = f"{q_c:.4f} m", f"{dq * mm:.2f} mm"
        print(f"{name:<16} {tau / 1000.0:>22.3f} {command:>12} {change:>14}")
    return 0


SENSOR_METHODS = (
    ("laser", "① w/L (laser)"),
    ("eq24", "② eq. (24)"),
    ("eq24_paper", "② eq. (24), paper's τ"),
    ("tip_angle", "② Δθ ≈ γ"),
    ("fit", "③ slope fit"),
)


def cmd_sensors(args: argparse.Namespace) -> int:
    """``boomkit sensors``: compensation angles from inclinometers, and a noise Monte Carlo."""
    boom = load(args.urdf, args.beams)
    load_case = _load_case(args)
    q = _joint_values(boom, args)
    if args.trials < 1:
        raise BoomkitError(f"--trials must be ≥ 1, got {args.trials}")
    layout = Inclinometers(
        fractions=tuple(args.at), noise_deg=args.noise_deg, bias_deg=args.bias_deg
    )
    noiseless = Inclinometers(fractions=layout.fractions, bias_deg=args.bias_deg)
    state, model_comp = _pose_and_command(boom, args, q, load_case)
    readings = read(boom, state, noiseless, noiseless.draw(None, len(boom.flex_links)))
    estimates = [estimate(item, r) for item, r in zip(state.links, readings, strict=True)]
    monte_carlo: dict[str, Any] | None = None
    if args.noise_deg > 0:
        monte_carlo = run_monte_carlo(
            boom,
            q,
            layout,
            args.trials,
            args.seed,
            args.method,
            load_case,
            args.frame,
            theory=args.theory,
        ).to_dict()
    if args.json:
        print(
            to_json(
                {
                    "q": q.tolist(),
                    "fractions": list(layout.fractions),
                    "noise_deg": args.noise_deg,
                    "bias_deg": args.bias_deg,
                    "links": [
                        {
                            "name": e.link,
                            "model": e.model,
                            **{key: getattr(e, key) for key, _ in SENSOR_METHODS},
                            "coefficients": e.coefficients.tolist(),
                            "readings": {
                                "positions": r.positions.tolist(),
                                "reference": r.reference,
                                "angles": r.angles.tolist(),
                                "tip_angle": r.tip_angle,
                            },
                        }
                        for e, r in zip(estimates, readings, strict=True)
                    ],
                    "deviation": state.deviation,
                    "model_residual": model_comp.residual,
                    "method": args.method,
                    "monte_carlo": monte_carlo,
                },
            )
        )
        return 0
    mm = 1000.0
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
        f"deviation {state.deviation * mm:.1f} mm; residual after model-based '{args.method}' "
        f"compensation {model_comp.residual * mm:.4f} mm"
    )
    if monte_carlo is not None:
        print(
            f"with σ = {args.noise_deg:g}° noise, sensor-based '{args.method}' compensation over "
            f"{args.trials} trials (seed {args.seed}): residual mean "
            f"{monte_carlo['mean'] * mm:.2f} mm, 95th percentile {monte_carlo['p95'] * mm:.2f} mm, "
            f"max {monte_carlo['max'] * mm:.2f} mm"
        )
    return 0


def cmd_view(args: argparse.Namespace) -> int:
    """``boomkit view``: draw the overlays in meshcat; serve them, or write an HTML file."""
    import signal
    import webbrowser
    from pathlib import Path

    need("meshcat")
    from boomkit.scene import build_scene
    from boomkit.viewer import Viewer

    boom = load(args.urdf, args.beams)
    load_case = _load_case(args)
    from boomkit.scene import MAX_EXAGGERATION

    if not (math.isfinite(args.exaggerate) and 0 < args.exaggerate <= MAX_EXAGGERATION):
        raise BoomkitError(
            f"--exaggerate must be a number in (0, {MAX_EXAGGERATION:g}] (1 is true scale), "
            f"got {args.exaggerate}"
        )
    html = None
    for option in ("html", "png"):
        given = getattr(args, option)
        if given is not None:
            check_writable(given, f"--{option}")
    if args.html is not None:
        html = Path(args.html)
    polyline = None
    if args.trajectory is not None:
        from boomkit.scene import path_scenes
        from boomkit.targets import read_trajectory

        polyline, q_path, rigid_path = read_trajectory(
            args.trajectory, boom.joint_names, _angular(boom)
        )
        for row in (*q_path, *rigid_path):
            boom.check_q(row, args.allow_outside_limits)
        scenes = path_scenes(
            boom, polyline, q_path, rigid_path, load_case, args.frame, args.theory,
            args.exaggerate, args.camera,
        )  # fmt: skip
        shown = None
    else:
        poses = [_joint_values(boom, args, q) for q in args.q]
        scenes = []
        for q in poses:
            state, comp = _pose_and_command(boom, args, q, load_case)
            scenes.append(build_scene(boom, state, comp, args.exaggerate, args.camera))
        shown = [list(q) for q in args.q] if not args.rad else None
    with Viewer(package_dirs=args.package_dir) as viewer:
        if len(scenes) == 1 and polyline is None:
            viewer.show(boom, scenes[0], None if shown is None else shown[0])
        else:
            viewer.animate(boom, scenes, shown, polyline)
        if html is not None or args.png is not None:
            page = viewer.static_html()
            if html is not None:
                write_atomically(html, page, "the HTML page")
                print(f"wrote {html}")
            if args.png is not None:
                from boomkit.snapshot import render_png

                write_atomically(args.png, render_png(page), "the picture")
                print(f"wrote {args.png}")
            return 0
        print(f"{viewer.url}")
        print(f"meshcat server pid {viewer.server_pid}; press Ctrl-C to stop", flush=True)
        if not args.no_browser:
            webbrowser.open(viewer.url, new=2)
        # Ctrl-C even when started in the background (where SIGINT is inherited as
        # ignored), and SIGTERM alike, end the wait so the server is stopped too.
        signal.signal(signal.SIGINT, signal.default_int_handler)
        signal.signal(signal.SIGTERM, lambda *_: sys.exit(0))
        try:
            while True:
                signal.pause()
        except KeyboardInterrupt:
            print("stopped", flush=True)
    return 0


def cmd_study(args: argparse.Namespace) -> int:
    """``boomkit study``: evaluate a pose study, stream its CSV, optionally plot it."""
    import os
    import tempfile
    from pathlib import Path

    from boomkit.study import Study, load_cases, parse_grid, random_poses, write_study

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
    cases = len(args.density or [None]) * len(args.payload or [None])
    poses = (
        parse_grid(args.grid, boom, args.max_poses // max(cases, 1))
        if args.grid is not None
        else random_poses(boom, args.random, args.seed, args.max_poses // max(cases, 1))
    )
    sensors = None
    if args.sensors:
        sensors = Inclinometers(fractions=tuple(args.at), noise_deg=args.noise_deg)
    loads = load_cases(
        args.density,
        args.payload,
        args.line_mass,
        wind_pressure=args.wind_pressure,
        wind_direction=tuple(args.wind_direction),
        tip_force=tuple(args.tip_force),
    )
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
    if summary.inaccurate:
        message += f"; {summary.inaccurate} row(s) beyond the accuracy of {args.theory} statics"
    print(message, file=sys.stderr)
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
                    "rows_beyond_accuracy": summary.inaccurate,
                    "seconds": summary.seconds,
                    "rows_per_second": rate,
                    "figures": [str(f) for f in figures],
                },
            )
        )
    return 0


def _target_options(boom: Boom, args: argparse.Namespace) -> tuple[np.ndarray | None, float | None]:
    """``--from`` and ``--pitch`` in SI units."""
    q_from = None
    if args.q_from is not None:
        q_from = _joint_values(boom, args, args.q_from, option="--from")
    pitch = None
    if args.pitch is not None:
        pitch = args.pitch if args.rad else math.radians(args.pitch)
    return q_from, pitch


def cmd_reach(args: argparse.Namespace) -> int:
    """``boomkit reach``: joint commands that put the deflected endpoint on a target."""
    boom = load(args.urdf, args.beams)
    q_from, pitch = _target_options(boom, args)
    result = boom.reach(
        args.target, pitch, q_from, _load_case(args), args.frame, args.theory,
        allow_large_deflection=args.allow_large_deflection,
    )  # fmt: skip
    if args.json:
        print(to_json(result.to_dict()))
        return 0
    mm = 1000.0
    aim = ", ".join(f"{v:.4f}" for v in result.target)
    print(f"{boom.urdf_path.name}: target ({aim}) m", end="")
    print("" if pitch is None else f", pitch {math.degrees(pitch):.4f}°", end="")
    print(f"; {result.theory} statics")
    rule = (
        "the task takes every joint"
        if pitch is not None and len(boom.joint_names) <= 4
        else ("nearest the reference pose " + ", ".join(_to_user(boom, result.q_from)))
    )
    print(f"redundancy: {rule}")
    print()
    print(f"{'joint':<16} {'command':>12} {'rigid IK':>12} {'difference':>14}")
    for name, qc, qr, ang in zip(
        boom.joint_names, result.q_command, result.rigid_q, _angular(boom), strict=True
    ):
        if ang:
            cells = (f"{math.degrees(qc):.4f}°", f"{math.degrees(qr):.4f}°")
            diff = f"{1000 * math.degrees(qc - qr):.2f} mdeg"
        else:
            cells, diff = (f"{qc:.4f} m", f"{qr:.4f} m"), f"{(qc - qr) * mm:.2f} mm"
        print(f"{name:<16} {cells[0]:>12} {cells[1]:>12} {diff:>14}")
    print()
    print(f"residual of the deflected endpoint at the command: {result.residual * mm:.6f} mm")
    print(f"last link's pitch at the command: {math.degrees(result.pitch):.4f}°")
    reaches = "" if result.rigid_reaches else " (the rigid boom cannot reach the target)"
    print(f"rigid IK (deflection ignored) misses by {result.rigid_miss * mm:.1f} mm{reaches}")
    if result.limited:
        print(f"on a limit: {', '.join(result.limited)}")
    return 0


def cmd_path(args: argparse.Namespace) -> int:
    """``boomkit path``: a trajectory along a polyline of endpoint targets, to CSV."""
    from boomkit.targets import path_csv, read_waypoints

    refuse_overwriting_input(args.output, args.urdf, args.beams, args.waypoints)
    check_writable(args.output, "-o")
    boom = load(args.urdf, args.beams)
    q_from, pitch = _target_options(boom, args)
    points, pitches = read_waypoints(args.waypoints)
    if pitch is not None:
        pitches = np.full(points.shape[0], pitch)
    max_step = args.max_joint_step if args.rad else math.radians(args.max_joint_step)
    result = boom.path(
        points, args.step, pitches, q_from, _load_case(args), args.frame, args.theory,
        max_joint_step=max_step, allow_large_deflection=args.allow_large_deflection,
    )  # fmt: skip
    done = result.q.shape[0]
    if done:
        write_atomically(args.output, path_csv(result, _angular(boom)), "the trajectory")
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
            f"{n} {v}" for n, v in zip(boom.joint_names, _to_user(boom, largest), strict=True)
        )
    )
    return 0


def cmd_sweep(args: argparse.Namespace) -> int:
    """``boomkit sweep``: a study of every design a spec's varied keys make, one row each."""
    from pathlib import Path

    from boomkit.generator import read_spec_data
    from boomkit.study import load_cases
    from boomkit.sweep import Poses, columns, design_boom, designs, parse_vary, write_sweep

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
    cols = columns(base, varies, args.spec)
    items = designs(base, varies)
    if args.random is not None and args.random < 1:
        raise BoomkitError(f"--random needs a count ≥ 1, got {args.random}")
    poses = Poses(grid=args.grid, random=args.random or 0, seed=args.seed)
    poses.of(design_boom(base, args.spec)[1])  # a bad grid is refused now, not in every row
    loads = load_cases(args.density, args.payload, args.line_mass)
    summary = write_sweep(
        items, varies, cols, poses, loads, args.output, args.theory, args.scheduler or None
    )
    if summary.interrupted:
        print(
            f"boomkit: interrupted: {len(summary.rows)} of {summary.designs} designs written to "
            f"{args.output} (whole rows)",
            file=sys.stderr,
        )
        return 130
    print(
        f"{len(summary.rows)} designs ({summary.refused} refused, their reasons in 'status') × "
        f"{len(loads)} load case(s) in {summary.seconds:.1f} s to {args.output}",
        file=sys.stderr,
    )
    if args.plots:
        from boomkit.plots import plot_sweep

        figures = plot_sweep(list(summary.rows), args.plots, Path(args.spec).stem)
        print(f"wrote {len(figures)} figure(s) to {args.plots}", file=sys.stderr)
    return 0


def cmd_make_urdf(args: argparse.Namespace) -> int:
    """``boomkit make-urdf``: generate a boom URDF from a spec, check it by loading it back."""
    from boomkit.generator import read_spec, write_urdf

    refuse_overwriting_input(args.output, args.spec)
    spec = read_spec(args.spec)
    boom = write_urdf(spec, args.output)
    state = boom.pose(np.zeros(len(boom.joint_names)), allow_outside_limits=True)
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
    load_case = _load_case(args)
    if args.inclinometers:
        readings = read_readings(
            args.measurements, boom, args.at, args.allow_outside_limits, load_case
        )
    else:
        measurements = read_measurements(args.measurements, boom, args.allow_outside_limits)
        if args.readings:
            readings = read_readings(
                args.readings, boom, args.at, args.allow_outside_limits, load_case
            )
    result = calibrate(
        boom,
        measurements,
        load=load_case,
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
    if args.json:
        print(
            to_json(
                {
                    "output": str(out),
                    "links": [
                        {
                            "name": name,
                            "EI_start": float(e0),
                            "EI": None if math.isinf(e) else float(e),
                            "rigid": bool(math.isinf(e)),
                            "EI_relative_std": None if math.isnan(s) else float(s),
                        }
                        for name, e0, e, s in zip(
                            result.links,
                            result.ei_start,
                            result.ei_fit,
                            result.ei_relative_std,
                            strict=True,
                        )
                    ],
                    "residuals": result.residuals.tolist(),
                    "rms": None if math.isnan(result.rms) else result.rms,
                    "reading_residuals": result.reading_residuals.tolist(),
                    "reading_rms": None if math.isnan(result.reading_rms) else result.reading_rms,
                    "condition": result.condition,
                    "warnings": list(result.warnings),
                },
            )
        )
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
        print(f"warning: {warning}")
    return 0


def main(argv: Sequence[str] | None = None) -> int:
    """Run the ``boomkit`` command line; return its exit status."""
    parser = get_argument_parser()
    args = parser.parse_args(argv)
    import warnings

    def one_line(message, category, filename, lineno, file=None, line=None):  # type: ignore[no-untyped-def]
        print(f"boomkit: warning: {message}", file=sys.stderr)

    warnings.showwarning = one_line
    try:
        return args.func(args)
    except BoomkitError as exc:
        message = " ".join(str(exc).split())  # one line, whatever the message holds
        if len(message) > MAX_MESSAGE:
            message = message[: MAX_MESSAGE - 12] + " … (cut)"
        print(f"boomkit: error: {message}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("boomkit: interrupted", file=sys.stderr)
        return 130
    except BrokenPipeError:
        # The reader went away (`boomkit pose … | head`): not an error of ours.
        _silence_stdout()
        return 0
    except OSError as exc:
        # stdout on a full disk or device (`> /dev/full`): one line, and nothing more.
        _silence_stdout()
        print(f"boomkit: error: cannot write the output ({exc.strerror})", file=sys.stderr)
        return 2


def _silence_stdout() -> None:
    """Point stdout at /dev/null, so that the flush at exit cannot fail again."""
    import os

    with contextlib.suppress(OSError, ValueError):
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())


if __name__ == "__main__":
    sys.exit(main())
