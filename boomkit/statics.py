"""Load cases and the loads on every flexible link, for one pose or many.

A :class:`LoadCase` is the Pinocchio model with a load case applied to its inertias
(density, line mass, payload), plus the per-link tables that turn the rigid statics of
a kinematic backend (:mod:`boomkit.kinematics`) into the loads on each flexible link.
Nothing here knows how many links a boom has: every flexible link is a cantilever
clamped at its joint, loaded by its own weight along the span and by the wrench its
distal subtree applies, which RNEA (zero velocity and acceleration) gives for any tree.
A joint driven by a cylinder passes that wrench partly through the cylinder, which
pushes on both links at its attachments (:class:`DriveForces`).
Every function takes a leading pose axis (n poses at once; n = 1 for a single pose).
"""

from __future__ import annotations

import dataclasses
import functools
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from boomkit import _loads
from boomkit.beam import BeamStiffness
from boomkit.drive_forces import (
    DriveForces,
    drive_forces,
    rigid_cylinders,
    rigid_drive_forces,
)
from boomkit.errors import LoadError
from boomkit.kernels import checked
from boomkit.kinematics import cross3, motion_subspaces
from boomkit.link_loads import LinkLoads, _PackedLoads, _Packing, line_load, outboard
from boomkit.loads import (
    Context,
    ForcePerLength,
    Load,
    MassPerLength,
    OwnMass,
    PointForceAt,
    PointMassAt,
)
from boomkit.model import BeamSpec, BoomModel, FlexLink, inertia_of
from boomkit.sections import section_model

checked("_loads")  # built, and from this source

__all__ = [
    "DriveForces",
    "LinkLoads",
    "LinkTable",
    "LoadCase",
    "beam_loads",
    "current_spans",
    "euler_ratios",
    "drive_forces",
    "external_wrenches",
    "line_load",
    "load_inputs",
    "load_points",
    "outboard",
    "rigid_cylinders",
    "rigid_drive_forces",
]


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
        line_forces: the forces per length along the span (wind, …).
        point_forces: the forces at points of the link (a tip force, …).
        area_shape: where stations give the section area A, the spread mass's
            distribution along the span as the span fractions of its corners and the
            weight per length there over the mean, ``(at, shape)`` with ∫₀¹ shape = 1
            (mixed with a uniform part to keep the URDF's centre of mass, see
            :func:`_assemble`); ``None`` spreads it linearly to the URDF's centre of mass.
        drive_points: where cylinders push on the link, joint frame [m], (d, 3): the
            rod ends of the cylinders driving its joint, the bases of those driving its
            child joints.
        drives: per drive point, the cylinder's index in :attr:`LoadCase.cylinders` and
            whether the point is its rod end (``True``) or its base.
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
    line_forces: tuple[ForcePerLength, ...] = ()
    point_forces: tuple[PointForceAt, ...] = ()
    area_shape: tuple[np.ndarray, np.ndarray] | None = None
    drive_points: np.ndarray = dataclasses.field(default_factory=lambda: np.zeros((0, 3)))
    drives: tuple[tuple[int, bool], ...] = ()

    @functools.cached_property
    def inputs(self) -> _Inputs:
        """Where each pose-dependent input of the link's loads sits in one input row."""
        return _Inputs(len(self.child_joints), len(self.point_forces), len(self.drives))

    @functools.cached_property
    def ramp_fractions(self) -> np.ndarray:
        """Span fractions where the own weight's ramps start (:func:`_area_ramps`), (r,)."""
        if self.area_shape is None or self.spread_mass <= 0:
            return np.zeros(0)
        return _area_ramps(self.area_shape)[2]


def _area_shape(spec: BeamSpec) -> tuple[np.ndarray, np.ndarray] | None:
    """The own weight's distribution following A(x) (:attr:`LinkTable.area_shape`)."""
    if not spec.tapered("A"):
        return None
    at = np.unique(np.concatenate([[0.0], spec.profile("A")[0], [1.0]]))  # type: ignore[index]
    area = spec.value_at("A", at)
    mean = float(np.sum((area[1:] + area[:-1]) / 2.0 * np.diff(at)))
    return at, area / mean


def _area_com(shape: tuple[np.ndarray, np.ndarray]) -> float:
    """The centre of a piecewise-linear shape of unit integral on [0, 1], as a fraction."""
    at, v = shape
    f0, f1, v0, v1 = at[:-1], at[1:], v[:-1], v[1:]
    # ∫ f·shape over each segment, exact for a linear shape.
    return float(np.sum((f1 - f0) * (v0 * (2 * f0 + f1) + v1 * (f0 + 2 * f1)) / 6.0))


def _area_ramps(
    shape: tuple[np.ndarray, np.ndarray],
) -> tuple[float, float, np.ndarray, np.ndarray]:
    """A piecewise-linear shape on [0, 1] as a linear part and ramps.

    shape(f) = s₀ + (s₁ − s₀) f + Σ cᵢ (f − fᵢ)₊: returns s₀, s₁, the fractions fᵢ of
    the inner corners and the changes of slope cᵢ there.
    """
    at, values = shape
    slopes = np.diff(values) / np.diff(at)
    return (
        float(values[0]),
        float(values[0] + slopes[0]),
        at[1:-1].copy(),
        np.diff(slopes),
    )


@dataclass(frozen=True)
class _Inputs:
    """The layout of a link's pose-dependent load inputs, one row per pose.

    Gravity in the joint frame (3), each child joint's wrench on the link (6 each), the
    force per length along the span (3), each point force (3 each) and each cylinder's
    force at its attachment (3 each), all in the joint frame: :func:`_assemble` is
    linear in them at a given span.
    """

    children: int
    points: int
    drives: int = 0

    @property
    def size(self) -> int:
        """Inputs per pose."""
        return 6 + 6 * self.children + 3 * self.points + 3 * self.drives

    @property
    def gravity(self) -> slice:
        """Gravity [m/s²]."""
        return slice(0, 3)

    @property
    def child(self) -> slice:
        """The child wrenches, (force, moment) each [N, N·m]."""
        return slice(3, 3 + 6 * self.children)

    @property
    def line(self) -> slice:
        """The force per length [N/m]."""
        return slice(3 + 6 * self.children, 6 + 6 * self.children)

    @property
    def point(self) -> slice:
        """The point forces [N]."""
        return slice(6 + 6 * self.children, 6 + 6 * self.children + 3 * self.points)

    @property
    def drive(self) -> slice:
        """The cylinder forces at their attachments [N]."""
        return slice(6 + 6 * self.children + 3 * self.points, self.size)


def _rod_inertia(mass: float, link: FlexLink) -> pin.Inertia:
    """Slender uniform rod along the span, about the joint origin."""
    L = link.length
    rot = link.jRb @ np.diag([0.0, mass * L * L / 12.0, mass * L * L / 12.0]) @ link.jRb.T
    return pin.Inertia(mass, link.axis * L / 2.0, rot)


def _context(boom: BoomModel, frame_id: int) -> Context:
    """Where the load terms of a case can act on this boom."""
    model = boom.model
    frame = model.frames[frame_id]
    frames = {}
    for name in dict.fromkeys(f.name for f in model.frames):
        f = model.frames[boom.frame_id(name)]
        frames[name] = (int(f.parentJoint), np.array(f.placement.translation))
    return Context(
        links=boom.flex_links,
        frame_joint=int(frame.parentJoint),
        frame_point=np.array(frame.placement.translation),
        frames=frames,
    )


class LoadCase:
    """A boom model under one load case, with the endpoint frame the payload hangs on.

    The load case's terms (:mod:`boomkit.loads`) say what they add through two hooks,
    masses and forces; this class applies the masses to the Pinocchio model's inertias
    and to each flexible link's table, and files each force with the link it acts on.

    Args:
        boom: the loaded boom model.
        load: the load case.
        frame_id: Pinocchio id of the endpoint frame.

    Raises:
        LoadError: a term cannot act on this boom (a density without section area, a
            wind without side area, a link that does not bend).
    """

    def __init__(self, boom: BoomModel, load: Load, frame_id: int) -> None:
        self.boom = boom
        self.load = load
        self.frame_id = frame_id
        ctx = _context(boom, frame_id)
        #: Where the terms act on this boom (what their hooks were given).
        self.context = ctx
        masses = [m for term in load.terms for m in term.masses(ctx)]
        forces = [f for term in load.terms for f in term.forces(ctx)]
        own: dict[int, float] = {}
        for m in masses:
            if isinstance(m, OwnMass):
                if m.link in own:
                    raise LoadError(
                        f"link '{boom.flex_links[m.link].name}' is given its own mass twice "
                        "(two densities); give one per link"
                    )
                own[m.link] = m.mass
        model = boom.model.copy()
        link_map = boom.links
        tables = []
        for k, link in enumerate(boom.flex_links):
            spread_mass, spread_com = link.mass, float(np.dot(link.com, link.axis))
            replaced = k in own
            if replaced:
                spread_mass = own[k]
                if link.mass > 0:
                    # Same distribution as the URDF's, scaled to the new mass.
                    scale = spread_mass / link.mass
                    new = pin.Inertia(
                        spread_mass, link.inertia.lever.copy(), link.inertia.inertia * scale
                    )
                else:
                    new = _rod_inertia(spread_mass, link)
                    spread_com = link.length / 2.0
                model.inertias[link.joint_id] = model.inertias[link.joint_id] - link.inertia + new
            line_mass = 0.0
            for m in masses:
                if isinstance(m, MassPerLength) and m.link == k:
                    line_mass += m.per_length
            if line_mass > 0:
                model.inertias[link.joint_id] = model.inertias[link.joint_id] + _rod_inertia(
                    line_mass * link.length, link
                )
            com_point = (
                link.com if (not replaced or link.mass > 0) else link.axis * link.length / 2.0
            )
            offset = com_point - spread_com * link.axis
            point_masses, points = [], []
            for f in boom.model.frames:
                if (
                    f.type == pin.BODY
                    and f.parentJoint == link.joint_id
                    and f.name != link.name
                    and f.name in link_map
                ):
                    inertia = f.placement.act(inertia_of(link_map[f.name]))
                    if inertia.mass > 0:
                        point_masses.append(inertia.mass)
                        points.append(np.array(inertia.lever))
            for m in masses:
                if isinstance(m, PointMassAt) and m.joint == link.joint_id:
                    point_masses.append(m.mass)
                    points.append(np.asarray(m.point, dtype=float))
            drives, drive_points = [], []
            for c, cyl in enumerate(boom.cylinders):
                if cyl.joint_id == link.joint_id:
                    drives.append((c, True))
                    drive_points.append(cyl.child_point)
                if cyl.parent_joint == link.joint_id:
                    drives.append((c, False))
                    drive_points.append(cyl.parent_point)
            tables.append(
                LinkTable(
                    link=link,
                    stiffness=section_model(link.spec),
                    spread_mass=spread_mass,
                    spread_com=spread_com,
                    spread_offset=offset,
                    line_mass=line_mass,
                    point_masses=np.array(point_masses),
                    point_positions=np.array(points).reshape(-1, 3),
                    child_joints=tuple(
                        c for c in range(1, model.njoints) if model.parents[c] == link.joint_id
                    ),
                    line_forces=tuple(
                        f for f in forces if isinstance(f, ForcePerLength) and f.link == k
                    ),
                    point_forces=tuple(
                        f
                        for f in forces
                        if isinstance(f, PointForceAt) and f.joint == link.joint_id
                    ),
                    area_shape=_area_shape(link.spec),
                    drive_points=np.array(drive_points, dtype=float).reshape(-1, 3),
                    drives=tuple(drives),
                )
            )
        for m in masses:
            if isinstance(m, PointMassAt):
                point = pin.Inertia(m.mass, np.asarray(m.point, dtype=float), np.zeros((3, 3)))
                model.inertias[m.joint] = model.inertias[m.joint] + point
        self.model = model
        self.tables: tuple[LinkTable, ...] = tuple(tables)
        self.line_forces = tuple(f for f in forces if isinstance(f, ForcePerLength))
        self.point_forces = tuple(f for f in forces if isinstance(f, PointForceAt))
        # Links whose loads act at pose-independent points — no telescopic span, no
        # prismatic child — have their loads tabulated once (see _Tabulated).
        revolute, subspace, _ = motion_subspaces(model)
        #: The cylinders driving joints, and the compliant joints (from the URDF).
        self.cylinders = boom.cylinders
        self.compliances = boom.compliances
        #: Each cylinder's joint axis in its joint's frame, (m, 3).
        self.cylinder_axes = np.array(
            [subspace[c.joint_id, 3:] for c in boom.cylinders], dtype=float
        ).reshape(-1, 3)
        #: Each compliant joint's motion subspace (linear, angular) in its frame, (mc, 6).
        self.compliance_subspaces = np.array(
            [subspace[c.joint_id] for c in boom.compliances], dtype=float
        ).reshape(-1, 6)
        prismatic = {i for i in range(1, model.njoints) if not revolute[i]}
        self.tabulated: dict[int, _Tabulated] = {}
        for k, t in enumerate(self.tables):
            if t.link.telescopic is None and not prismatic & set(t.child_joints):
                origins = [np.array(model.jointPlacements[c].translation) for c in t.child_joints]
                self.tabulated[k] = _Tabulated(t, np.array(origins).reshape(-1, 3))
        #: What the loads kernels (boomkit/_loads.c) read of this case.
        self.kernel = _KernelTables(self)
        #: Every link's span when fixed (the telescopic ones' are replaced per pose) [m].
        self.fixed_spans = np.array([t.link.length for t in self.tables], dtype=float)
        self.telescopic = tuple(
            (k, t.link) for k, t in enumerate(self.tables) if t.link.telescopic is not None
        )

    @property
    def gravity(self) -> np.ndarray:
        """Gravity acceleration in the base frame in [m/s²], (3,), read-only."""
        gravity = self.__dict__.get("_gravity")
        if gravity is None:
            gravity = self.__dict__["_gravity"] = np.array(self.model.gravity.linear)
            gravity.flags.writeable = False
        return gravity


#: The critical total weight of a uniform cantilever column is this many EI/L².
_SELF_WEIGHT_CRITICAL = 7.837


def euler_ratios(tables: Sequence[LinkTable], loads: Sequence[LinkLoads]) -> np.ndarray:
    """Each link's compression over its own Euler load, (n, links).

    The link as a cantilever clamped at its joint, by Dunkerley's sum (a lower bound
    of the critical load, within a few per cent): every point force pushing towards
    the root at a from it over π²EI/4a², plus the axial self-weight over 7.84 EI/L²
    (the critical total weight of a uniform cantilever), EI the smaller of its two.

    The ratio of link k is Σⱼ max(−Fⱼ,ₓ, 0) 4aⱼ² / (π² EI) + max(−A, 0) L² / (7.837 EI),
    A = L (q_root,ₓ + q_tip,ₓ) / 2 + Σᵢ rampᵢ,ₓ (L − sᵢ)² / 2 the axial part of the
    distributed load's resultant (its ramps' too); one kernel call for every link
    (``boomkit/_loads.c``), read straight from the loads kernel's block where the loads
    are all of it.
    """
    ei = np.array([min(t.stiffness.EI, t.stiffness.EI_lateral) for t in tables], dtype=float)
    ei = ei.reshape(len(loads))
    packed = [ld.__dict__.get("_packed") for ld in loads]
    first = packed[0] if packed else None
    if first is not None and all(p is not None and p[0] is first[0] for p in packed):
        # Straight from the loads kernel's block: no view of it made.
        block = first[0]
        out = np.empty((block.shape[0], len(loads)))
        table = np.array([(p[1].at, p[1].k, p[1].r) for p in packed if p], dtype=np.int64)
        _loads.euler_block(ei, _SELF_WEIGHT_CRITICAL, block, table, out)
        return out
    out = np.empty((loads[0].length.shape[0] if loads else 0, len(loads)))
    parts = [
        (ld.length, ld.q_root, ld.q_tip, ld.forces, ld.positions, ld.ramps, ld.ramp_positions)
        for ld in loads
    ]
    _loads.euler(ei, _SELF_WEIGHT_CRITICAL, parts, out)
    return out


def current_spans(case: LoadCase, liMi: np.ndarray) -> np.ndarray:
    """Every flexible link's span at n poses [m], (n, nlinks).

    Telescopic spans follow their prismatic child's current origin.

    Raises:
        LoadError: a telescopic span collapses.
    """
    out = np.empty((liMi.shape[0], case.fixed_spans.size))
    out[:] = case.fixed_spans
    for k, link in case.telescopic:
        span = liMi[:, link.telescopic, :3, 3] @ link.axis
        if np.any(span <= 1e-6):
            raise LoadError(
                f"the span of link '{link.name}' collapses at this pose "
                f"({float(span.min()):.3g} m to its telescopic joint); extend the joint"
            )
        out[:, k] = span
    return out


def _line_row(link: FlexLink, force: ForcePerLength) -> list[float]:
    """A force per length as the kernels read it (``LINE`` in boomkit/_loads.c).

    The base-frame vector v, the span axis e in the joint frame, whether only the part
    of v normal to the span acts, and the scale s: in the joint frame (rotation R) it
    is s Rᵀ v, or s Rᵀ (v − (a·v) a) with a = R e for a normal one (a pressure on the
    link's side) [N/m].
    """
    return [*np.asarray(force.vector, dtype=float), *link.axis, float(force.normal), force.scale]


def external_wrenches(case: LoadCase, oMi: np.ndarray) -> np.ndarray | None:
    """External wrenches (forces per length, point forces) on each joint's body, joint frame.

    Each force per length q (:func:`_line_row`) as its resultant q·L at the span's
    centre, each point force Rᵀ f at its point (``external`` in boomkit/_loads.c).

    Returns:
        (n, njoints, 6), force then moment about the joint origin [N, N·m]; ``None``
        when the load case has none.
    """
    tables = case.kernel.external
    if tables is None:
        return None
    fext = np.empty((oMi.shape[0], case.model.njoints, 6))
    _loads.external(np.ascontiguousarray(oMi), tables[0], tables[1], fext)
    return fext


def _assemble(
    t: LinkTable,
    L: np.ndarray,
    inputs: np.ndarray,
    child_points: np.ndarray,
) -> LinkLoads:
    """The loads on one link from its pose-dependent inputs, all in its joint frame.

    Linear in ``inputs`` at a given span (which is what lets :class:`LoadCase` tabulate
    it once for links of fixed geometry).

    Args:
        t: the link's table.
        L: its span [m], (n,).
        inputs: gravity, the child wrenches, the force per length and the point forces
            of each pose in the link's layout (:attr:`LinkTable.inputs`), (n, size).
        child_points: the child joints' origins [m], (n, nc, 3).
    """
    n = L.shape[0]
    layout = t.inputs
    link = t.link
    axis = link.axis
    Lc = L[:, None]
    zero = np.zeros((n, 3))
    g_j = inputs[:, layout.gravity]
    child = inputs[:, layout.child].reshape(n, layout.children, 6)
    tips = inputs[:, layout.point].reshape(n, layout.points, 3)
    forces = [child[:, i, :3] for i in range(layout.children)]
    moments = [child[:, i, 3:] for i in range(layout.children)]
    points = [child_points[:, i] for i in range(layout.children)]
    for mass, p in zip(t.point_masses, t.point_positions, strict=True):
        forces.append(mass * g_j)
        points.append(np.broadcast_to(p, (n, 3)))
        moments.append(zero)
    q_root = t.line_mass * g_j + inputs[:, layout.line]
    q_tip = q_root.copy()
    weight = t.spread_mass * g_j
    sc = t.spread_com
    ramps = np.zeros((n, 0, 3))
    ramp_positions = np.zeros((n, 0))
    if t.spread_mass > 0 and t.area_shape is not None:
        # The weight follows the area A(x), piecewise linear: a linear part and ramps at
        # the inner corners, in fractions of the current span (telescopic spans too),
        # mixed with a uniform part (a line mass spread with it, a pipeline) so that
        # its centre is the URDF's: share α of it follows A(x), centre α c_A + (1 − α)/2.
        s0, s1, at, kinks = _area_ramps(t.area_shape)
        c_area = _area_com(t.area_shape)
        if abs(c_area - 0.5) > 1e-9:
            alpha = np.clip((sc / Lc - 0.5) / (c_area - 0.5), 0.0, 1.0)
        else:
            alpha = np.ones_like(Lc)
        per = weight / Lc
        q_root = q_root + (alpha * s0 + 1.0 - alpha) * per
        q_tip = q_tip + (alpha * s1 + 1.0 - alpha) * per
        ramps = kinks[None, :, None] * (alpha * per / Lc)[:, None, :]
        ramp_positions = at[None, :] * Lc
        sc = (alpha[:, 0] * c_area + (1.0 - alpha[:, 0]) / 2.0) * L
        if t.spread_offset.any():
            forces.append(zero)
            points.append(sc[:, None] * axis)
            moments.append(cross3(t.spread_offset, weight))
    elif t.spread_mass > 0:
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
    for i, p in enumerate(t.point_forces):
        forces.append(tips[:, i])
        points.append(np.broadcast_to(np.asarray(p.point, dtype=float), (n, 3)))
        moments.append(zero)
    # The cylinders' forces last, after what the load case gives (see _Inputs).
    pushes = inputs[:, layout.drive].reshape(n, layout.drives, 3)
    for i, p in enumerate(t.drive_points):
        forces.append(pushes[:, i])
        points.append(np.broadcast_to(p, (n, 3)))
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
        ramps=ramps @ jRb,
        ramp_positions=ramp_positions,
    )


class _Tabulated:
    """The loads of a link of fixed geometry as one constant linear map of its inputs.

    Inputs, per pose, in the link's layout (:attr:`LinkTable.inputs`); outputs: q_root,
    q_tip (3 each), the point forces and moments (3 each per point), then the own
    weight's ramps (3 each), beam frame. Built by feeding unit inputs through
    :func:`_assemble`, so the formula stays in one place; the loads kernel
    (:func:`beam_loads`) applies it.
    """

    def __init__(self, t: LinkTable, points: np.ndarray) -> None:
        size = t.inputs.size
        nc = t.inputs.children
        loads = _assemble(
            t, np.full(size, t.link.length), np.eye(size), np.broadcast_to(points, (size, nc, 3))
        )
        self.positions = loads.positions[0].copy()
        self.count = self.positions.size
        #: The own weight's ramps (a tapered area): their starts [m], (r,).
        self.ramp_positions = loads.ramp_positions[0].copy()
        self.matrix = np.concatenate(
            [
                loads.q_root,
                loads.q_tip,
                loads.forces.reshape(size, -1),
                loads.moments.reshape(size, -1),
                loads.ramps.reshape(size, -1),
            ],
            axis=1,
        )


_new = object.__new__


class _KernelTables:
    """What the loads kernels (boomkit/_loads.c) read of a load case, built once.

    Attributes:
        index: the int64 table ``loads`` takes: the counts, then every link's row
            (``LINK`` columns), its children's and its cylinder attachments' rows.
        values: the float64 one: gravity, the forces per length, the point forces,
            then the tabulated links' matrices and constants.
        inputs: per link, its columns in a row of every link's inputs.
        total: the width of that row.
        width: the width of a row of the packed loads' block.
        packings: per link, where its packed loads sit in the block; ``None`` for a
            link that is not tabulated (:attr:`LoadCase.tabulated`), whose loads are
            assembled from its inputs per pose (:func:`_assemble`).
        external: the index and values ``external`` takes (the counts and joints;
            the forces per length's rows and the point forces'), ``None`` without
            forces.
    """

    def __init__(self, case: LoadCase) -> None:
        links: list[list[int]] = []
        children: list[tuple[int, int]] = []
        drives: list[tuple[int, int, int]] = []
        lines: list[list[float]] = []
        points: list[np.ndarray] = []
        matrices: list[np.ndarray] = []
        constants: list[np.ndarray] = [np.zeros(0)]
        driven = {c.joint_id: i for i, c in enumerate(case.cylinders)}
        self.inputs: list[slice] = []
        self.packings: list[_Packing | None] = []
        # In the values, gravity, the forces per length and the point forces, then every
        # matrix, then every link's constants: where the matrices and constants start.
        matrix_at = 3 + sum(8 * len(t.line_forces) + 3 * len(t.point_forces) for t in case.tables)
        constant_at = matrix_at + sum(tab.matrix.size for tab in case.tabulated.values())
        total = width = 0
        for k, t in enumerate(case.tables):
            size = t.inputs.size
            row = [t.link.joint_id, total, size, len(t.child_joints), len(children)]
            row += [len(t.line_forces), len(lines), len(t.point_forces), len(points)]
            row += [len(t.drives), len(drives)]
            children += [(c, driven.get(c, -1)) for c in t.child_joints]
            lines += [_line_row(t.link, f) for f in t.line_forces]
            points += [np.asarray(p.force, dtype=float) for p in t.point_forces]
            drives += [(c, int(rod), case.cylinders[c].joint_id) for c, rod in t.drives]
            self.inputs.append(slice(total, total + size))
            total += size
            tab = case.tabulated.get(k)
            if tab is None:
                row += [-1, 0, 0, 0, 0, 0]
                self.packings.append(None)
            else:
                count, ramps = tab.count, tab.ramp_positions.size
                packed = tab.matrix.shape[1]
                row += [matrix_at, packed, count, ramps, width, constant_at]
                matrices.append(tab.matrix.ravel())
                constants += [tab.positions, tab.ramp_positions]
                matrix_at += tab.matrix.size
                constant_at += count + ramps
                self.packings.append(_Packing(width, count, ramps))
                width += 1 + packed + count + ramps
            links.append(row)
        self.total, self.width = total, width
        #: Every link's point loads from the load case (:func:`load_points`) where every
        #: link is tabulated, else ``None`` (a telescopic link's vary with its span).
        self.points: tuple[int, ...] | None = None
        if all(p is not None for p in self.packings):
            self.points = tuple(
                p.k - t.inputs.drives  # type: ignore[union-attr]
                for p, t in zip(self.packings, case.tables, strict=True)
            )
        counts = [len(links), len(children), len(drives), len(lines), len(points)]
        self.index = np.concatenate(
            [
                np.array(counts, dtype=np.int64),
                np.array(links, dtype=np.int64).ravel(),
                np.array(children, dtype=np.int64).ravel(),
                np.array(drives, dtype=np.int64).ravel(),
            ]
        )
        self.values = np.concatenate(
            [
                case.gravity,
                np.array(lines, dtype=float).ravel(),
                np.array(points, dtype=float).ravel(),
                *matrices,
                *constants,
            ]
        )
        self.external: tuple[np.ndarray, np.ndarray] | None = None
        if case.line_forces or case.point_forces:
            line_joints, line_rows = [], []
            for f in case.line_forces:
                link = case.tables[f.link].link
                line_joints.append(link.joint_id)
                centre = link.axis * link.length / 2.0
                line_rows.append([*_line_row(link, f), link.length, *centre])
            counts = [len(case.line_forces), len(case.point_forces)]
            point_joints = [p.joint for p in case.point_forces]
            self.external = (
                np.array([*counts, *line_joints, *point_joints], dtype=np.int64),
                np.concatenate(
                    [
                        np.array(line_rows, dtype=float).ravel(),
                        np.array([[*p.point, *p.force] for p in case.point_forces]).ravel(),
                    ]
                ),
            )


def load_inputs(
    case: LoadCase,
    liMi: np.ndarray,
    oMi: np.ndarray,
    wrench: np.ndarray,
    spans: np.ndarray,
    drives: DriveForces | None,
) -> tuple[np.ndarray, np.ndarray]:
    """Every link's load inputs, and the packed loads of those of fixed geometry.

    One call of the loads kernel (``loads`` in boomkit/_loads.c) for every link and pose.
    Arguments as :func:`beam_loads`'s, with ``drives`` given where the case has
    cylinders.

    Returns:
        The inputs (n, total), each link's row at its columns
        (:attr:`_KernelTables.inputs`) in its layout (:attr:`LinkTable.inputs`); the
        block (n, width) of the fixed-geometry links' loads (:class:`_Packing`).
    """
    n = liMi.shape[0]
    kernel = case.kernel
    inputs = np.empty((n, kernel.total))
    block = np.empty((n, kernel.width))
    force = direction = held = None
    if drives is not None:
        force = np.ascontiguousarray(drives.force)
        direction = np.ascontiguousarray(drives.direction)
        held = np.ascontiguousarray(drives.wrench)
    _loads.loads(
        np.ascontiguousarray(liMi),
        np.ascontiguousarray(oMi),
        np.ascontiguousarray(wrench),
        np.ascontiguousarray(spans),
        force,
        direction,
        held,
        kernel.index,
        kernel.values,
        inputs,
        block,
    )
    return inputs, block


def load_points(case: LoadCase, loads: Sequence[LinkLoads]) -> list[int]:
    """How many point loads of every link the load case gives (the cylinders' after them)."""
    points = case.kernel.points
    if points is not None:
        return list(points)
    out = []
    for t, packing, ld in zip(case.tables, case.kernel.packings, loads, strict=True):
        count = ld.positions.shape[1] if packing is None else packing.k
        out.append(count - t.inputs.drives)
    return out


def beam_loads(
    case: LoadCase,
    liMi: np.ndarray,
    oMi: np.ndarray,
    wrench: np.ndarray,
    spans: np.ndarray,
    drives: DriveForces | None = None,
) -> tuple[LinkLoads, ...]:
    """The cantilever loads on every flexible link at n poses.

    A joint driven by a cylinder passes its subtree's wrench to the parent link partly
    through the pin (the wrench less the cylinder's) and partly through the cylinder's
    base; the driven link takes the cylinder's push at its rod end (:class:`DriveForces`).
    Each cylinder force is the last point load of its link (after the load case's).

    Every link's inputs, and the loads of the links of fixed geometry (their inputs times
    their constant map, :class:`_Tabulated`), come from one kernel call
    (:func:`load_inputs`); the other links' loads are assembled from their inputs
    (:func:`_assemble`).

    Args:
        case: the load case.
        liMi: joint placements relative to their parents, (n, njoints, 4, 4).
        oMi: joint placements in the base frame, (n, njoints, 4, 4).
        wrench: the wrench each joint transmits to its subtree, joint frame, (n,
            njoints, 6), after RNEA with the load case's external wrenches.
        spans: current spans, (n, nlinks), from :func:`current_spans`.
        drives: the cylinders' forces; ``None``: on the rigid geometry ``liMi``.

    Returns:
        Per flexible link, its loads in its beam frame.
    """
    if case.cylinders and drives is None:
        drives = rigid_drive_forces(case, liMi, wrench)
    inputs, block = load_inputs(case, liMi, oMi, wrench, spans, drives)
    kernel = case.kernel
    out: list[LinkLoads] = []
    for k, (t, packing) in enumerate(zip(case.tables, kernel.packings, strict=True)):
        if packing is None:
            points = liMi[:, list(t.child_joints)][..., :3, 3]
            out.append(_assemble(t, spans[:, k], inputs[:, kernel.inputs[k]], points))
        else:
            ld = _new(_PackedLoads)
            # The block and where the loads sit in it: the engine's influence matrices
            # take the packed loads straight from it.
            ld.__dict__["_packed"] = (block, packing)
            out.append(ld)
    return tuple(out)
