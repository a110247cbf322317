"""Statics through Pinocchio: load cases, gravity torques, joint wrenches, beam loads.

A :class:`LoadCase` is the Pinocchio model with a load case applied to its inertias
(density, line mass, payload), plus the per-link tables that turn one pose's
Pinocchio results into the loads on each flexible link. Nothing here knows how many
links a boom has: every flexible link is a cantilever clamped at its joint, loaded
by its own weight along the span and by the wrench its distal subtree applies,
which Pinocchio's RNEA (zero velocity and acceleration) gives for any tree.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from boomkit.beam import BeamStiffness, CantileverLoad
from boomkit.errors import LoadError
from boomkit.model import BoomModel, FlexLink, Load, _inertia_of

__all__ = ["LinkTable", "LoadCase", "StaticsResult", "solve_statics"]


@dataclass(frozen=True)
class LinkTable:
    """Pose-independent data of one flexible link under a load case.

    Attributes:
        link: the flexible link.
        stiffness: its section stiffnesses.
        spread_mass: mass spread along the span in [kg] (the link's own, after the
            load case).
        spread_com: axial position of that mass's centre in [m].
        spread_offset: offset of that centre from the span axis in the joint frame [m], (3,).
        line_mass: mass added uniformly along the span in [kg/m].
        point_masses: masses rigidly attached to the link in [kg], (k,).
        point_positions: their centres in the joint frame in [m], (k, 3).
        child_joints: Pinocchio ids of the joints whose parent is this link's joint.
    """

    link: FlexLink
    stiffness: BeamStiffness
    spread_mass: float
    spread_com: float
    spread_offset: np.ndarray
    line_mass: float
    point_masses: np.ndarray
    point_positions: np.ndarray
    child_joints: tuple[int, ...]


def _rod_inertia(mass: float, link: FlexLink) -> pin.Inertia:
    """Slender uniform rod along the span, about the joint origin."""
    L = link.length
    rot = link.jRb @ np.diag([0.0, mass * L * L / 12.0, mass * L * L / 12.0]) @ link.jRb.T
    return pin.Inertia(mass, link.axis * L / 2.0, rot)


class LoadCase:
    """A boom model under one load case, with the endpoint frame the payload hangs on.

    Args:
        boom: the loaded boom model.
        load: the load case.
        frame_id: Pinocchio id of the endpoint frame.

    Raises:
        LoadError: a density is asked for but a flexible link has no section area.
    """

    def __init__(self, boom: BoomModel, load: Load, frame_id: int) -> None:
        self.boom = boom
        self.load = load
        self.frame_id = frame_id
        model = boom.model.copy()
        link_map = boom.urdf.link_map
        tables = []
        for link in boom.flex_links:
            own = link.inertia
            spread_mass, spread_com = link.mass, float(np.dot(link.com, link.axis))
            if load.density is not None:
                if link.spec.A is None:
                    raise LoadError(
                        f"density load case needs the section area of link '{link.name}': "
                        'add A="..." (m²) to its <beam>'
                    )
                spread_mass = load.density * link.spec.A * link.length
                if link.mass > 0:
                    # Same distribution as the URDF's, scaled to the new mass.
                    scale = spread_mass / link.mass
                    new = pin.Inertia(spread_mass, own.lever.copy(), own.inertia * scale)
                else:
                    new = _rod_inertia(spread_mass, link)
                    spread_com = link.length / 2.0
                model.inertias[link.joint_id] = model.inertias[link.joint_id] - own + new
            if load.line_mass > 0:
                model.inertias[link.joint_id] = model.inertias[link.joint_id] + _rod_inertia(
                    load.line_mass * link.length, link
                )
            com_point = (
                link.com
                if (load.density is None or link.mass > 0)
                else link.axis * link.length / 2.0
            )
            offset = com_point - spread_com * link.axis
            masses, points = [], []
            for f in boom.model.frames:
                if (
                    f.type == pin.BODY
                    and f.parentJoint == link.joint_id
                    and f.name != link.name
                    and f.name in link_map
                ):
                    inertia = f.placement.act(_inertia_of(link_map[f.name]))
                    if inertia.mass > 0:
                        masses.append(inertia.mass)
                        points.append(np.array(inertia.lever))
            tables.append(
                LinkTable(
                    link=link,
                    stiffness=BeamStiffness(
                        EI=link.spec.EI,
                        EI_lateral=link.spec.EI_lateral,
                        EA=link.spec.EA,
                        GJ=link.spec.GJ,
                    ),
                    spread_mass=spread_mass,
                    spread_com=spread_com,
                    spread_offset=offset,
                    line_mass=load.line_mass,
                    point_masses=np.array(masses),
                    point_positions=np.array(points).reshape(-1, 3),
                    child_joints=tuple(
                        c for c in range(1, model.njoints) if model.parents[c] == link.joint_id
                    ),
                )
            )
        if load.payload > 0:
            frame = model.frames[frame_id]
            point = pin.Inertia(load.payload, np.zeros(3), np.zeros((3, 3)))
            model.inertias[frame.parentJoint] = model.inertias[
                frame.parentJoint
            ] + frame.placement.act(point)
            for k, t in enumerate(tables):
                if t.link.joint_id == frame.parentJoint:
                    tables[k] = LinkTable(
                        **{
                            **t.__dict__,
                            "point_masses": np.append(t.point_masses, load.payload),
                            "point_positions": np.vstack(
                                [t.point_positions, frame.placement.translation]
                            ),
                        }
                    )
        if load.wind_pressure > 0:
            bare = [t.link.name for t in tables if t.link.side_area is None]
            if bare:
                raise LoadError(
                    f"wind needs the side area of link(s) {', '.join(bare)}: give a <visual> "
                    'box or add side_area="..." (m²) to the <beam>'
                )
        self.model = model
        self.data = model.createData()
        self.tables: tuple[LinkTable, ...] = tuple(tables)
        self._zero = np.zeros(model.nv)
        self.wind = load.wind_pressure * np.asarray(load.wind_direction)  # [Pa] along d
        self.tip_force = np.asarray(load.tip_force, dtype=float)  # [N], base frame
        self.frame_joint = model.frames[frame_id].parentJoint
        self.frame_point = np.array(model.frames[frame_id].placement.translation)

    @property
    def gravity(self) -> np.ndarray:
        """Gravity acceleration in the base frame in [m/s²], (3,)."""
        return np.array(self.model.gravity.linear)


@dataclass(frozen=True)
class StaticsResult:
    """Rigid statics at one pose.

    Attributes:
        gravity_torque: g(q), the joint torques [N·m] (forces [N] for prismatic
            joints) that hold the boom against gravity, (nv,).
        static_torque: the torques that hold it against gravity and the external loads
            (wind, tip force), (nv,); equal to ``gravity_torque`` without them.
        joint_wrench: wrench each joint transmits to its subtree, in its own frame,
            as (force [N], moment [N·m]) stacked, (njoints − 1, 6).
        beam_loads: the cantilever loads on each flexible link, in its beam frame.
    """

    gravity_torque: np.ndarray
    joint_wrench: np.ndarray
    beam_loads: tuple[CantileverLoad, ...]
    static_torque: np.ndarray | None = None

    def __post_init__(self) -> None:
        n = np.shape(self.gravity_torque)[0]
        if np.shape(self.joint_wrench) != (n, 6):
            raise ValueError(
                f"joint_wrench has shape {np.shape(self.joint_wrench)}, expected ({n}, 6)"
            )


def _on_span(
    link: FlexLink,
    forces: list[np.ndarray],
    points: list[np.ndarray],
    moments: list[np.ndarray],
    span: float,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Move point loads (joint frame) onto the span axis: force plus transfer moment."""
    if not forces:
        return np.zeros((0, 3)), np.zeros(0), np.zeros((0, 3))
    f = np.array(forces)
    p = np.array(points)
    m = np.array(moments)
    s = np.clip(p @ link.axis, 0.0, span)
    m = m + np.cross(p - s[:, None] * link.axis, f)
    return f, s, m


def solve_statics(case: LoadCase, q: np.ndarray) -> StaticsResult:
    """Gravity torques, joint wrenches and beam loads at the Pinocchio configuration ``q``.

    Args:
        case: the load case.
        q: Pinocchio configuration vector, (nq,).

    Returns:
        The statics at ``q``; ``case.data`` then holds Pinocchio's kinematics at ``q``.
    """
    model, data = case.model, case.data
    # RNEA fills liMi and f but not oMi, which the gravity direction per link needs.
    pin.forwardKinematics(model, data, q)
    external = external_forces(case, [data.oMi[j].rotation for j in range(model.njoints)])
    if external is None:
        tau = pin.rnea(model, data, q, case._zero, case._zero).copy()
        static = tau
    else:
        gravity_only = pin.computeGeneralizedGravity(model, data, q).copy()
        static = pin.rnea(model, data, q, case._zero, case._zero, external).copy()
        tau = gravity_only
    wrench = np.array(
        [np.concatenate([data.f[j].linear, data.f[j].angular]) for j in range(1, model.njoints)]
    ).reshape(-1, 6)
    gravity = case.gravity
    loads = []
    for t in case.tables:
        link = t.link
        j = link.joint_id
        g_j = data.oMi[j].rotation.T @ gravity
        L = current_span(link, data.liMi)
        forces: list[np.ndarray] = []
        points: list[np.ndarray] = []
        moments: list[np.ndarray] = []
        # The distal subtree of each child joint pushes on this link with −f[c].
        for c in t.child_joints:
            rot = data.liMi[c].rotation
            forces.append(-(rot @ data.f[c].linear))
            moments.append(-(rot @ data.f[c].angular))
            points.append(np.array(data.liMi[c].translation))
        for mass, p in zip(t.point_masses, t.point_positions, strict=True):
            forces.append(mass * g_j)
            points.append(p)
            moments.append(np.zeros(3))
        q_root = np.zeros(3)
        q_tip = np.zeros(3)
        weight = t.spread_mass * g_j
        sc = t.spread_com
        if t.spread_mass > 0:
            if L / 3.0 <= sc <= 2.0 * L / 3.0:
                # Linear distribution with the URDF's mass and axial centre of mass:
                # ∫q = W and ∫q·s = W·sc give q(0) = (4 − 6 sc/L) W/L, q(L) = (6 sc/L − 2) W/L.
                q_root = q_root + (4.0 - 6.0 * sc / L) * weight / L
                q_tip = q_tip + (6.0 * sc / L - 2.0) * weight / L
                if np.any(t.spread_offset):
                    forces.append(np.zeros(3))
                    points.append(sc * link.axis)
                    moments.append(np.cross(t.spread_offset, weight))
            else:
                # No non-negative linear load has this centre of mass: lump it there.
                forces.append(weight)
                points.append(sc * link.axis + t.spread_offset)
                moments.append(np.zeros(3))
        if t.line_mass > 0:
            q_root = q_root + t.line_mass * g_j
            q_tip = q_tip + t.line_mass * g_j
        if case.wind.any():
            wind = wind_per_length(link, data.oMi[j].rotation, case.wind)
            q_root = q_root + wind
            q_tip = q_tip + wind
        if case.tip_force.any() and case.frame_joint == j:
            forces.append(data.oMi[j].rotation.T @ case.tip_force)
            points.append(case.frame_point)
            moments.append(np.zeros(3))
        f, s, m = _on_span(link, forces, points, moments, L)
        bRj = link.jRb.T
        loads.append(
            CantileverLoad(
                length=L,
                q_root=bRj @ q_root,
                q_tip=bRj @ q_tip,
                forces=f @ link.jRb,
                force_positions=s,
                moments=m @ link.jRb,
                moment_positions=s,
            )
        )
    return StaticsResult(
        gravity_torque=tau, joint_wrench=wrench, beam_loads=tuple(loads), static_torque=static
    )


def current_span(link: FlexLink, liMi) -> float:
    """Span of a link at the current pose [m]: to its telescopic child's current origin."""
    if link.telescopic is None:
        return link.length
    span = float(np.asarray(liMi[link.telescopic].translation) @ link.axis)
    if span <= 1e-6:
        raise LoadError(
            f"the span of link '{link.name}' collapses at this pose ({span:.3g} m to its "
            "telescopic joint); extend the joint"
        )
    return span


def wind_per_length(link: FlexLink, rotation: np.ndarray, wind: np.ndarray) -> np.ndarray:
    """Wind force per length on a link [N/m] in its joint frame.

    ``wind`` is the pressure times the direction, base frame, [Pa]; the part of it normal
    to the span acts on the link's side area.
    """
    axis = rotation @ link.axis
    normal = wind - (wind @ axis) * axis
    return rotation.T @ normal * (link.side_area / link.length)  # per length of the URDF span


def external_forces(case: LoadCase, rotations: list[np.ndarray]) -> list | None:
    """Pinocchio external forces (local joint frames) of the wind and the tip force.

    ``rotations`` are the joints' orientations in the base frame; ``None`` when the
    load case has no external load.
    """
    if not (case.wind.any() or case.tip_force.any()):
        return None
    fext = [pin.Force.Zero() for _ in range(case.model.njoints)]
    if case.wind.any():
        for t in case.tables:
            j = t.link.joint_id
            force = wind_per_length(t.link, rotations[j], case.wind) * t.link.length
            centre = t.link.axis * t.link.length / 2.0
            fext[j] = fext[j] + pin.Force(force, np.cross(centre, force))
    if case.tip_force.any():
        j = case.frame_joint
        force = rotations[j].T @ case.tip_force
        fext[j] = fext[j] + pin.Force(force, np.cross(case.frame_point, force))
    return fext
