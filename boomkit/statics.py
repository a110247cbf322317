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
from boomkit.kinematics import cross3, motion_subspaces
from boomkit.model import BoomModel, FlexLink, Load, inertia_of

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
                    inertia = f.placement.act(inertia_of(link_map[f.name]))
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
        self.has_wind = bool(self.wind.any())
        self.has_tip_force = bool(self.tip_force.any())
        # Links whose loads act at pose-independent points — no telescopic span, no
        # prismatic child — have their loads tabulated once (see _Tabulated).
        revolute = motion_subspaces(model)[0]
        prismatic = {i for i in range(1, model.njoints) if not revolute[i]}
        self.tabulated: dict[int, _Tabulated] = {}
        for k, t in enumerate(self.tables):
            if t.link.telescopic is None and not prismatic & set(t.child_joints):
                origins = [np.array(model.jointPlacements[c].translation) for c in t.child_joints]
                self.tabulated[k] = _Tabulated(self, t, np.array(origins).reshape(-1, 3))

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
        n, k = self.positions.shape
        if (
            self.length.shape != (n,)
            or self.q_root.shape != (n, 3)
            or self.q_tip.shape != (n, 3)
            or self.forces.shape != (n, k, 3)
            or self.moments.shape != (n, k, 3)
        ):
            raise ValueError(
                f"LinkLoads: {n} poses and {k} point loads, but length {self.length.shape}, "
                f"q_root {self.q_root.shape}, q_tip {self.q_tip.shape}, forces "
                f"{self.forces.shape}, moments {self.moments.shape}"
            )

    def select(self, keep: np.ndarray) -> LinkLoads:
        """The poses ``keep`` (indices or a mask) of these loads."""
        return LinkLoads(
            length=self.length[keep],
            q_root=self.q_root[keep],
            q_tip=self.q_tip[keep],
            forces=self.forces[keep],
            moments=self.moments[keep],
            positions=self.positions[keep],
        )

    def at(self, i: int) -> CantileverLoad:
        """The loads of pose ``i`` as a :class:`~boomkit.beam.CantileverLoad`."""
        return CantileverLoad.trusted(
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
    if not (case.has_wind or case.has_tip_force):
        return None
    n = oMi.shape[0]
    fext = np.zeros((n, case.model.njoints, 6))
    if case.has_wind:
        for t in case.tables:
            j = t.link.joint_id
            force = wind_per_length(t, oMi[:, j, :3, :3], case.wind) * t.link.length
            centre = t.link.axis * t.link.length / 2.0
            fext[:, j, :3] += force
            fext[:, j, 3:] += cross3(centre, force)
    if case.has_tip_force:
        j = case.frame_joint
        force = np.einsum("nki,k->ni", oMi[:, j, :3, :3], case.tip_force)
        fext[:, j, :3] += force
        fext[:, j, 3:] += cross3(case.frame_point, force)
    return fext


def _assemble(
    case: LoadCase,
    t: LinkTable,
    L: np.ndarray,
    g_j: np.ndarray,
    child: np.ndarray,
    child_points: np.ndarray,
    wind: np.ndarray,
    tip: np.ndarray,
) -> LinkLoads:
    """The loads on one link from its pose-dependent inputs, all in its joint frame.

    Linear in ``g_j``, ``child``, ``wind`` and ``tip`` at a given span (which is what lets
    :class:`LoadCase` tabulate it once for links of fixed geometry).

    Args:
        case: the load case.
        t: the link's table.
        L: its span [m], (n,).
        g_j: gravity [m/s²], (n, 3).
        child: the wrench each child joint's subtree applies to the link, (force,
            moment) at the child's origin [N, N·m], (n, nc, 6).
        child_points: the child joints' origins [m], (n, nc, 3).
        wind: wind force per length [N/m], (n, 3).
        tip: the tip force [N], (n, 3) (zero unless the endpoint frame rides here).
    """
    n = L.shape[0]
    link = t.link
    axis = link.axis
    Lc = L[:, None]
    zero = np.zeros((n, 3))
    forces = [child[:, i, :3] for i in range(child.shape[1])]
    moments = [child[:, i, 3:] for i in range(child.shape[1])]
    points = [child_points[:, i] for i in range(child.shape[1])]
    for mass, p in zip(t.point_masses, t.point_positions, strict=True):
        forces.append(mass * g_j)
        points.append(np.broadcast_to(p, (n, 3)))
        moments.append(zero)
    q_root = t.line_mass * g_j + wind
    q_tip = q_root.copy()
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
        if t.spread_offset.any():
            forces.append(zero)
            points.append(np.broadcast_to(sc * axis, (n, 3)))
            moments.append(np.where(spread, cross3(t.spread_offset, weight), 0.0))
    if case.has_tip_force and case.frame_joint == link.joint_id:
        forces.append(tip)
        points.append(np.broadcast_to(case.frame_point, (n, 3)))
        moments.append(zero)
    if forces:
        f = np.stack(forces, axis=1)
        p = np.stack(points, axis=1)
        m = np.stack(moments, axis=1)
        # Onto the span axis: the force, plus its transfer moment.
        s = np.clip(p @ axis, 0.0, Lc)
        m = m + cross3(p - s[..., None] * axis, f)
    else:
        f = m = np.zeros((n, 0, 3))
        s = np.zeros((n, 0))
    jRb = link.jRb
    return LinkLoads(
        length=L,
        q_root=q_root @ jRb,
        q_tip=q_tip @ jRb,
        forces=f @ jRb,
        moments=m @ jRb,
        positions=s,
    )


class _Tabulated:
    """The loads of a link of fixed geometry as one constant linear map of its inputs.

    Inputs, per pose: gravity in the joint frame (3), each child's wrench (6 each), the
    wind per length (3) and the tip force (3); outputs: q_root, q_tip (3 each), the
    point forces and moments (3 each per point), beam frame. Built by feeding unit
    inputs through :func:`_assemble`, so the formula stays in one place.
    """

    def __init__(self, case: LoadCase, t: LinkTable, points: np.ndarray) -> None:
        nc = len(t.child_joints)
        size = 9 + 6 * nc
        basis = np.eye(size)
        L = np.full(size, t.link.length)
        loads = _assemble(
            case,
            t,
            L,
            basis[:, 0:3],
            basis[:, 3 : 3 + 6 * nc].reshape(size, nc, 6),
            np.broadcast_to(points, (size, nc, 3)),
            basis[:, 3 + 6 * nc : 6 + 6 * nc],
            basis[:, 6 + 6 * nc :],
        )
        self.positions = loads.positions[0].copy()
        self.count = self.positions.size
        self.matrix = np.concatenate(
            [
                loads.q_root,
                loads.q_tip,
                loads.forces.reshape(size, -1),
                loads.moments.reshape(size, -1),
            ],
            axis=1,
        )

    def loads(self, L: np.ndarray, inputs: np.ndarray) -> LinkLoads:
        n, k = inputs.shape[0], self.count
        u = inputs @ self.matrix
        return LinkLoads(
            length=L,
            q_root=u[:, 0:3],
            q_tip=u[:, 3:6],
            forces=u[:, 6 : 6 + 3 * k].reshape(n, k, 3),
            moments=u[:, 6 + 3 * k :].reshape(n, k, 3),
            positions=self.positions[None].repeat(n, 0),
        )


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
        j = t.link.joint_id
        rot_j = oMi[:, j, :3, :3]
        nc = len(t.child_joints)
        # The inputs of _assemble side by side: gravity, the child wrenches, wind, tip force.
        inputs = np.zeros((n, 9 + 6 * nc))
        inputs[:, 0:3] = case.gravity @ rot_j
        # The distal subtree of each child joint pushes on this link with −f[c].
        for i, c in enumerate(t.child_joints):
            rot = liMi[:, c, :3, :3]
            inputs[:, 3 + 6 * i : 6 + 6 * i] = -(rot @ wrench[:, c, :3, None])[..., 0]
            inputs[:, 6 + 6 * i : 9 + 6 * i] = -(rot @ wrench[:, c, 3:, None])[..., 0]
        if case.has_wind:
            inputs[:, 3 + 6 * nc : 6 + 6 * nc] = wind_per_length(t, rot_j, case.wind)
        if case.has_tip_force and case.frame_joint == j:
            inputs[:, 6 + 6 * nc :] = case.tip_force @ rot_j
        table = case.tabulated.get(k)
        if table is None:
            points = liMi[:, list(t.child_joints)][..., :3, 3]
            child = inputs[:, 3 : 3 + 6 * nc].reshape(n, nc, 6)
            out.append(
                _assemble(
                    case,
                    t,
                    spans[:, k],
                    inputs[:, 0:3],
                    child,
                    points,
                    inputs[:, 3 + 6 * nc : 6 + 6 * nc],
                    inputs[:, 6 + 6 * nc :],
                )  # fmt: skip
            )
        else:
            out.append(table.loads(spans[:, k], inputs))
    return tuple(out)
