"""Load cases and the loads on every flexible link, for one pose or many.

A :class:`LoadCase` is the Pinocchio model with a load case applied to its inertias
(density, line mass, payload), plus the per-link tables that turn the rigid statics of
a kinematic backend (:mod:`boomkit.kinematics`) into the loads on each flexible link.
Nothing here knows how many links a boom has: every flexible link is a cantilever
clamped at its joint, loaded by its own weight along the span and by the wrench its
distal subtree applies, which RNEA (zero velocity and acceleration) gives for any tree.
Every function takes a leading pose axis (n poses at once; n = 1 for a single pose).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from boomkit.beam import BeamStiffness, CantileverLoad
from boomkit.errors import LoadError
from boomkit.model import BoomModel, FlexLink, Load, _inertia_of

__all__ = ["LinkLoads", "LinkTable", "LoadCase", "beam_loads", "external_wrenches"]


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
        side_area: the area the link shows to wind [m²] (0 when unknown).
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
    side_area: float = 0.0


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
        link_map = boom.links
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
                    side_area=link.side_area or 0.0,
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
        self.tables: tuple[LinkTable, ...] = tuple(tables)
        self.wind = load.wind_pressure * np.asarray(load.wind_direction)  # [Pa] along d
        self.tip_force = np.asarray(load.tip_force, dtype=float)  # [N], base frame
        self.frame_joint = model.frames[frame_id].parentJoint
        self.frame_point = np.array(model.frames[frame_id].placement.translation)

    @property
    def gravity(self) -> np.ndarray:
        """Gravity acceleration in the base frame in [m/s²], (3,)."""
        return np.array(self.model.gravity.linear)


@dataclass(frozen=True)
class LinkLoads:
    """The cantilever loads on one flexible link at n poses, in its beam frame.

    Point forces and moments share their positions (a force moved onto the span axis
    brings its transfer moment along).

    Attributes:
        length: current span L [m], (n,).
        q_root: distributed load per length at x = 0 [N/m], (n, 3).
        q_tip: distributed load per length at x = L [N/m], (n, 3); linear in between.
        forces: point forces [N], (n, k, 3).
        moments: point moments [N·m], (n, k, 3).
        positions: where they act, in [0, L] [m], (n, k).
    """

    length: np.ndarray
    q_root: np.ndarray
    q_tip: np.ndarray
    forces: np.ndarray
    moments: np.ndarray
    positions: np.ndarray

    def __post_init__(self) -> None:
        n = np.shape(self.length)[0]
        k = np.shape(self.positions)[1]
        for name, shape in (
            ("q_root", (n, 3)),
            ("q_tip", (n, 3)),
            ("forces", (n, k, 3)),
            ("moments", (n, k, 3)),
        ):
            if np.shape(getattr(self, name)) != shape:
                raise ValueError(f"LinkLoads.{name} has shape {np.shape(getattr(self, name))}")

    def at(self, i: int) -> CantileverLoad:
        """The loads of pose ``i`` as a :class:`~boomkit.beam.CantileverLoad`."""
        return CantileverLoad(
            length=float(self.length[i]),
            q_root=self.q_root[i],
            q_tip=self.q_tip[i],
            forces=self.forces[i],
            force_positions=self.positions[i],
            moments=self.moments[i],
            moment_positions=self.positions[i],
        )


def current_spans(case: LoadCase, liMi: np.ndarray) -> np.ndarray:
    """Every flexible link's span at n poses [m], (n, nlinks).

    Telescopic spans follow their prismatic child's current origin.

    Raises:
        LoadError: a telescopic span collapses.
    """
    n = liMi.shape[0]
    out = np.empty((n, len(case.tables)))
    for k, t in enumerate(case.tables):
        link = t.link
        if link.telescopic is None:
            out[:, k] = link.length
            continue
        span = liMi[:, link.telescopic, :3, 3] @ link.axis
        if np.any(span <= 1e-6):
            raise LoadError(
                f"the span of link '{link.name}' collapses at this pose "
                f"({float(span.min()):.3g} m to its telescopic joint); extend the joint"
            )
        out[:, k] = span
    return out


def wind_per_length(table: LinkTable, rotation: np.ndarray, wind: np.ndarray) -> np.ndarray:
    """Wind force per length on a link [N/m] in its joint frame, (n, 3).

    ``rotation`` is the link joint's orientation (n, 3, 3); ``wind`` the pressure times
    the direction, base frame, [Pa]. The part of it normal to the span acts on the
    link's side area, spread over the URDF span.
    """
    axis = rotation @ table.link.axis
    normal = wind - (axis @ wind)[:, None] * axis
    return np.einsum("nki,nk->ni", rotation, normal) * (table.side_area / table.link.length)


def external_wrenches(case: LoadCase, oMi: np.ndarray) -> np.ndarray | None:
    """External wrenches (wind, tip force) on each joint's body, joint frame, (n, njoints, 6).

    ``None`` when the load case has none.
    """
    if not (case.wind.any() or case.tip_force.any()):
        return None
    n = oMi.shape[0]
    fext = np.zeros((n, case.model.njoints, 6))
    if case.wind.any():
        for t in case.tables:
            j = t.link.joint_id
            force = wind_per_length(t, oMi[:, j, :3, :3], case.wind) * t.link.length
            centre = t.link.axis * t.link.length / 2.0
            fext[:, j, :3] += force
            fext[:, j, 3:] += np.cross(centre, force)
    if case.tip_force.any():
        j = case.frame_joint
        force = np.einsum("nki,k->ni", oMi[:, j, :3, :3], case.tip_force)
        fext[:, j, :3] += force
        fext[:, j, 3:] += np.cross(case.frame_point, force)
    return fext


def beam_loads(
    case: LoadCase, liMi: np.ndarray, oMi: np.ndarray, wrench: np.ndarray, spans: np.ndarray
) -> tuple[LinkLoads, ...]:
    """The cantilever loads on every flexible link at n poses.

    Args:
        case: the load case.
        liMi: joint placements relative to their parents, (n, njoints, 4, 4).
        oMi: joint placements in the base frame, (n, njoints, 4, 4).
        wrench: the wrench each joint transmits to its subtree, joint frame, (n,
            njoints, 6), after RNEA with the load case's external wrenches.
        spans: current spans, (n, nlinks), from :func:`current_spans`.

    Returns:
        Per flexible link, its loads in its beam frame.
    """
    n = liMi.shape[0]
    out = []
    for k, t in enumerate(case.tables):
        link = t.link
        j, axis = link.joint_id, link.axis
        rot_j = oMi[:, j, :3, :3]
        L = spans[:, k]
        Lc = L[:, None]
        g_j = np.einsum("nki,k->ni", rot_j, case.gravity)
        forces: list[np.ndarray] = []
        points: list[np.ndarray] = []
        moments: list[np.ndarray] = []
        zero = np.zeros((n, 3))
        # The distal subtree of each child joint pushes on this link with −f[c].
        for c in t.child_joints:
            rot = liMi[:, c, :3, :3]
            forces.append(-np.einsum("nij,nj->ni", rot, wrench[:, c, :3]))
            moments.append(-np.einsum("nij,nj->ni", rot, wrench[:, c, 3:]))
            points.append(liMi[:, c, :3, 3])
        for mass, p in zip(t.point_masses, t.point_positions, strict=True):
            forces.append(mass * g_j)
            points.append(np.broadcast_to(p, (n, 3)))
            moments.append(zero)
        q_root = np.zeros((n, 3))
        q_tip = np.zeros((n, 3))
        weight = t.spread_mass * g_j
        sc = t.spread_com
        if t.spread_mass > 0:
            # Linear distribution with the URDF's mass and axial centre of mass:
            # ∫q = W and ∫q·s = W·sc give q(0) = (4 − 6 sc/L) W/L, q(L) = (6 sc/L − 2) W/L.
            # No non-negative linear load has a centre of mass outside the middle third:
            # it is lumped there instead.
            spread = ((L / 3.0 <= sc) & (sc <= 2.0 * L / 3.0))[:, None]
            q_root = q_root + np.where(spread, (4.0 - 6.0 * sc / Lc) * weight / Lc, 0.0)
            q_tip = q_tip + np.where(spread, (6.0 * sc / Lc - 2.0) * weight / Lc, 0.0)
            if not spread.all():
                forces.append(np.where(spread, 0.0, weight))
                points.append(np.broadcast_to(sc * axis + t.spread_offset, (n, 3)))
                moments.append(zero)
            if np.any(t.spread_offset):
                forces.append(zero)
                points.append(np.broadcast_to(sc * axis, (n, 3)))
                moments.append(np.where(spread, np.cross(t.spread_offset, weight), 0.0))
        if t.line_mass > 0:
            q_root = q_root + t.line_mass * g_j
            q_tip = q_tip + t.line_mass * g_j
        if case.wind.any():
            wind = wind_per_length(t, rot_j, case.wind)
            q_root = q_root + wind
            q_tip = q_tip + wind
        if case.tip_force.any() and case.frame_joint == j:
            forces.append(np.einsum("nki,k->ni", rot_j, case.tip_force))
            points.append(np.broadcast_to(case.frame_point, (n, 3)))
            moments.append(zero)
        if forces:
            f = np.stack(forces, axis=1)
            p = np.stack(points, axis=1)
            m = np.stack(moments, axis=1)
            # Onto the span axis: the force, plus its transfer moment.
            s = np.clip(p @ axis, 0.0, Lc)
            m = m + np.cross(p - s[..., None] * axis, f)
        else:
            f = m = np.zeros((n, 0, 3))
            s = np.zeros((n, 0))
        jRb = link.jRb
        out.append(
            LinkLoads(
                length=L,
                q_root=q_root @ jRb,
                q_tip=q_tip @ jRb,
                forces=f @ jRb,
                moments=m @ jRb,
                positions=s,
            )
        )
    return tuple(out)
