"""Command line: ``boomkit info`` and ``boomkit pose``.

A thin layer over the Python API: every subcommand parses its options, calls
:mod:`boomkit`, and formats the result. Bad input of any kind ends in one line on
stderr and exit status 2.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from collections.abc import Sequence

import numpy as np

from boomkit.boom import Boom, load
from boomkit.deflection import PoseState
from boomkit.errors import BoomkitError, PoseError
from boomkit.model import Load

__all__ = ["get_argument_parser", "main"]


class _Parser(argparse.ArgumentParser):
    """Argument parser whose usage errors are one line and exit status 2."""

    def error(self, message: str) -> None:  # type: ignore[override]
        """Print one line naming the problem and exit with status 2."""
        self.exit(2, f"{self.prog}: error: {message} (see '{self.prog} --help')\n")


def _add_boom_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("urdf", help="boom URDF file")
    parser.add_argument(
        "--beams", metavar="FILE", help="TOML side file of beam properties keyed by link name"
    )


def get_argument_parser() -> argparse.ArgumentParser:
    """The ``boomkit`` argument parser with its subcommands."""
    parser = _Parser(
        prog="boomkit",
        description="Static deflection of booms with long flexible links, from URDF.",
    )
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", required=True)

    info = sub.add_parser("info", help="joints, links, masses and beam properties of a boom")
    _add_boom_arguments(info)
    info.add_argument("--json", action="store_true", help="print one JSON object (SI units)")
    info.set_defaults(func=cmd_info)

    pose = sub.add_parser("pose", help="rigid and deflected endpoint at one pose")
    _add_boom_arguments(pose)
    pose.add_argument(
        "--q",
        nargs="+",
        type=float,
        required=True,
        metavar="Q",
        help="one value per joint, in degrees (metres for prismatic joints)",
    )
    pose.add_argument("--rad", action="store_true", help="angles of --q are in radians")
    pose.add_argument(
        "--density",
        type=float,
        metavar="KG_M3",
        help="equivalent density of every flexible link [kg/m³] (mass = density × A × L)",
    )
    pose.add_argument(
        "--payload", type=float, default=0.0, metavar="KG", help="point mass at the endpoint [kg]"
    )
    pose.add_argument(
        "--line-mass",
        type=float,
        default=0.0,
        metavar="KG_PER_M",
        help="mass added along every flexible link [kg/m], e.g. concrete in the pipeline",
    )
    pose.add_argument("--frame", metavar="NAME", help="endpoint frame (default: the boom's tip)")
    pose.add_argument(
        "--allow-outside-limits", action="store_true", help="evaluate poses outside joint ranges"
    )
    pose.add_argument("--json", action="store_true", help="print one JSON object (SI units)")
    pose.set_defaults(func=cmd_pose)
    return parser


def _angular(boom: Boom) -> np.ndarray:
    """Which joints of q are angles (revolute, continuous) rather than lengths."""
    joints = boom.boom_model.urdf.joint_map
    return np.array([joints[n].type != "prismatic" for n in boom.joint_names])


def _to_user(boom: Boom, values: np.ndarray) -> list[str]:
    ang = _angular(boom)
    return [
        f"{math.degrees(v):.3f}°" if a else f"{v:.4f} m" for v, a in zip(values, ang, strict=True)
    ]


def cmd_info(args: argparse.Namespace) -> int:
    """``boomkit info``: print the boom's joints, links and beam properties."""
    boom = load(args.urdf, args.beams)
    bm = boom.boom_model
    joints = bm.urdf.joint_map
    flex = {f.name: f for f in boom.flex_links}
    joint_rows = [
        {
            "name": n,
            "type": joints[n].type,
            "lower": float(lo),
            "upper": float(hi),
            "axis": [float(x) for x in ax],
        }
        for n, lo, hi, ax in zip(
            boom.joint_names, boom.lower, boom.upper, bm.joint_axes, strict=True
        )
    ]
    link_rows = []
    for name in bm.link_names:
        row: dict[str, object] = {"name": name, "mass": boom.link_mass(name)}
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
            json.dumps(
                {
                    "urdf": str(bm.path),
                    "joints": joint_rows,
                    "links": link_rows,
                    "total_mass": boom.total_mass,
                    "default_frame": boom.default_frame,
                },
                indent=2,
            )
        )
        return 0
    print(f"{bm.path}: {bm.urdf.robot.name}, {len(joint_rows)} joints, {len(flex)} flexible links")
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


def pose_to_dict(state: PoseState) -> dict[str, object]:
    """The JSON form of a pose state, in SI units (m, rad, N·m)."""
    return {
        "q": state.q.tolist(),
        "joints": list(state.joint_names),
        "frame": state.frame,
        "load": {
            "density": state.load.density,
            "payload": state.load.payload,
            "line_mass": state.load.line_mass,
        },
        "endpoint": {
            "rigid": state.endpoint_rigid.tolist(),
            "deflected": state.endpoint_deflected.tolist(),
        },
        "deviation": state.deviation,
        "deviation_vector": state.deviation_vector.tolist(),
        "gravity_torque": state.gravity_torque.tolist(),
        "links": [
            {
                "name": link.name,
                "joint": link.joint,
                "length": link.length,
                "tip_deflection": link.tip_deflection.tolist(),
                "tip_rotation": link.tip_rotation,
                "elastic_tip_displacement": link.elastic_tip_displacement.tolist(),
            }
            for link in state.links
        ],
    }


def cmd_pose(args: argparse.Namespace) -> int:
    """``boomkit pose``: rigid and deflected endpoint, deviation, torques."""
    boom = load(args.urdf, args.beams)
    load_case = Load(density=args.density, payload=args.payload, line_mass=args.line_mass)
    values = np.asarray(args.q, dtype=float)
    if values.size != len(boom.joint_names):
        raise PoseError(
            f"--q needs {len(boom.joint_names)} values ({', '.join(boom.joint_names)}), "
            f"got {values.size}"
        )
    if not args.rad:
        values = np.where(_angular(boom), np.radians(values), values)
    state = boom.pose(
        values, load=load_case, frame=args.frame, allow_outside_limits=args.allow_outside_limits
    )
    if args.json:
        print(json.dumps(pose_to_dict(state), indent=2))
        return 0
    mm = 1000.0
    print(f"{boom.path.name}: frame '{state.frame}'", end="")
    density = "URDF masses" if args.density is None else f"density {args.density:g} kg/m³"
    print(f"; {density}, payload {args.payload:g} kg, line mass {args.line_mass:g} kg/m")
    print(
        "q: "
        + ", ".join(
            f"{n} {v}" for n, v in zip(boom.joint_names, _to_user(boom, state.q), strict=True)
        )
    )
    print()
    print(f"{'':<20} {'x [mm]':>11} {'y [mm]':>11} {'z [mm]':>11}")
    for label, vec in (
        ("rigid endpoint", state.endpoint_rigid),
        ("deflected endpoint", state.endpoint_deflected),
        ("deflected − rigid", state.deviation_vector),
    ):
        print(f"{label:<20} " + " ".join(f"{v * mm:>11.1f}" for v in vec))
    print(f"{'deviation':<20} {state.deviation * mm:>11.1f} mm")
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
    print(f"{'joint':<16} {'gravity torque [kN·m]':>22}")
    for name, tau in zip(state.joint_names, state.gravity_torque, strict=True):
        print(f"{name:<16} {tau / 1000.0:>22.3f}")
    return 0


def main(argv: Sequence[str] | None = None) -> int:
    """Run the ``boomkit`` command line; return its exit status."""
    parser = get_argument_parser()
    args = parser.parse_args(argv)
    try:
        return args.func(args)
    except BoomkitError as exc:
        print(f"boomkit: error: {exc}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
