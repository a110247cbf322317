"""``boomkit pose``: the rigid, deflected and compensated endpoint at one pose."""

from __future__ import annotations

import argparse
import math
from typing import Any

import numpy as np

from boomkit.boom import load
from boomkit.cli.common import (
    B,
    add_boom_arguments,
    add_command,
    add_limits_argument,
    add_pose_arguments,
    add_sensor_positions,
    add_theory_argument,
    angular,
    joint_values,
    pose_and_command,
    to_user,
)
from boomkit.cli.loads import add_load_arguments, load_case, load_summary
from boomkit.compensation import METHODS
from boomkit.files import to_json
from boomkit.states import PoseState

NAME = "pose"
EXAMPLES = (
    "examples:\n"
    f"  boomkit pose {B} --q 0 5 -5 35\n"
    f"  boomkit pose {B} --q 0 5 -5 35 --payload 200 --line-mass 29.5 --json\n"
    f"  boomkit pose {B} --q 0 53 -5 35 --density 19646 --theory second-order"
)


def add_parser(subparsers: Any) -> None:
    """Add ``pose`` to the ``boomkit`` subcommands."""
    parser = add_command(subparsers, NAME, EXAMPLES, cmd_pose)
    add_boom_arguments(parser)
    add_pose_arguments(parser)
    add_load_arguments(parser)
    add_limits_argument(parser, "evaluate poses outside joint ranges")
    parser.add_argument(
        "--method",
        choices=METHODS,
        default="exact",
        help="compensation method",
    )
    parser.add_argument(
        "--from-sensors",
        action="store_true",
        help="compensate from simulated inclinometers (method ③) instead of the model",
    )
    add_sensor_positions(parser)
    parser.add_argument("--json", action="store_true", help="print one JSON object (SI units)")
    add_theory_argument(parser)


def cmd_pose(args: argparse.Namespace) -> int:
    """``boomkit pose``: rigid, deflected and compensated endpoint, torques."""
    boom = load(args.urdf, args.beams)
    case = load_case(args)
    q = joint_values(boom, args)
    source = None
    if args.from_sensors:
        from boomkit.sensors import Inclinometers, SensorSource  # only for method ③

        source = SensorSource(Inclinometers(fractions=tuple(args.at)))
    state, comp = pose_and_command(boom, args, q, case, source)
    if args.json:
        data = state.to_dict()
        data["endpoint"]["compensated"] = comp.endpoint_compensated.tolist()  # type: ignore[index]
        data["compensation"] = comp.to_dict()
        print(to_json(data))
        return 0
    mm = 1000.0
    print(f"{boom.urdf_path.name}: frame '{state.frame}'; {load_summary(args)}")
    if state.theory == "second-order":
        print(f"second-order statics (equilibrium on the bent boom, {state.iterations} iterations)")
    else:
        print("linear statics (loads on the rigid geometry)")
    print(
        "q: "
        + ", ".join(f"{n} {v}" for n, v in zip(boom.joint_names, to_user(boom, q), strict=True))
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
    # The stress columns only where a link gives its section modulus (and f_y).
    stresses = any(link.max_stress is not None for link in state.links)
    utilised = any(link.utilisation is not None for link in state.links)
    print(
        f"{'link':<16} {'L [m]':>7} {'tip dx [mm]':>12} {'tip dy [mm]':>12} {'tip dz [mm]':>12} "
        f"{'own rot [°]':>12}"
        + (f" {'σ max [MPa]':>12} {'at [m]':>7}" if stresses else "")
        + (f" {'utilisation':>11}" if utilised else "")
    )
    for link in state.links:
        d = link.tip_deflection * mm
        line = (
            f"{link.name:<16} {link.length:>7.3f} {d[0]:>12.1f} {d[1]:>12.1f} {d[2]:>12.1f} "
            f"{math.degrees(link.tip_rotation):>12.4f}"
        )
        if stresses:
            if link.max_stress is None or link.max_stress_at is None:
                line += f" {'—':>12} {'':>7}"
            else:
                line += f" {link.max_stress / 1e6:>12.1f} {link.max_stress_at:>7.2f}"
        if utilised:
            u = link.utilisation
            line += f" {'—':>11}" if u is None else f" {u:>11.3f}"
        print(line)
    print()
    # What a controller is given: the commanded angle, and the change in millidegrees
    # (the JSON keeps radians).
    print(f"{'joint':<16} {'gravity torque [kN·m]':>22} {'commanded':>12} {'change':>14}")
    for name, tau, q_c, dq, ang in zip(
        state.joint_names,
        state.gravity_torque,
        comp.q_command,
        comp.dq,
        angular(boom),
        strict=True,
    ):
        if ang:
            command, change = f"{math.degrees(q_c):.4f}°", f"{1000 * math.degrees(dq):.2f} mdeg"
        else:
            command, change = f"{q_c:.4f} m", f"{dq * mm:.2f} mm"
        print(f"{name:<16} {tau / 1000.0:>22.3f} {command:>12} {change:>14}")
    _print_drives(state, angular(boom))
    return 0


def _print_drives(state: PoseState, angular_joints: np.ndarray) -> None:
    """The cylinders' forces and strokes, the compliant joints' turns (if the boom has any)."""
    if state.cylinders:
        print()
        print(
            f"{'cylinder':<16} {'force [kN]':>12} {'length [mm]':>12} {'stroke Δ [mm]':>14} "
            f"{'joint turn':>14}"
        )
        for c in state.cylinders:
            print(
                f"{c.joint:<16} {c.force / 1000.0:>12.3f} {c.length * 1000.0:>12.1f} "
                f"{c.stroke_change * 1000.0:>14.3f} "
                f"{1000 * math.degrees(c.joint_turn):>9.2f} mdeg"
            )
        print(f"{'':<16} (force: compression positive; stroke Δ: bent less rigid length)")
    if state.compliances:
        print()
        print(f"{'compliant joint':<16} {'torque [kN·m]':>14} {'joint turn':>14}")
        for j in state.compliances:
            if angular_joints[state.joint_names.index(j.joint)]:
                turn = f"{1000 * math.degrees(j.joint_turn):>9.2f} mdeg"
                torque = f"{j.torque / 1000.0:>14.3f}"
            else:
                turn = f"{1000 * j.joint_turn:>11.3f} mm"
                torque = f"{j.torque / 1000.0:>11.3f} kN"
            print(f"{j.joint:<16} {torque} {turn}")
