"""An independent 3D frame model of a serial boom in OpenSees, shared by tests and bench.

OpenSeesPy (``openseespy`` on PyPI; its Linux wheel needs Debian's ``libblas3`` and
``liblapack3``) is a second FE peer beside PyNite and a faster one: elastic
beam-column elements with a linear geometric transformation for first-order statics,
or the corotational one for geometric non-linearity (equilibrium on the deflected
geometry), solved by Newton in load steps.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import openseespy.opensees as ops

import boomkit
from boomkit import loads
from boomkit.model import BeamSpec

E = 2.06e11  # [Pa], only to turn stiffnesses into FE section properties
ELEMENTS_PER_LINK = 8
BIG = 1e6  # section property standing in for "rigid" (EA, GJ given as inf)
#: A rigid cylinder (no ``stiffness``) and a cylinder's stiff offsets from the span axis
#: to its attachments are this many times stiffer than the stiffest link.
RIGID = 1e4


@dataclass
class FEResult:
    """What the FE frame gives: the endpoint's displacement, the cylinders' forces."""

    displacement: np.ndarray
    #: Axial force of each cylinder [N], compression positive, by driven joint.
    cylinder_forces: dict[str, float] = field(default_factory=dict)
    #: Every element's end forces, by link (:data:`EndForces`).
    ends: dict[str, list[tuple[float, float, np.ndarray]]] = field(default_factory=dict)


def _in_scope(term: object, name: str) -> bool:
    links = getattr(term, "links", None)
    return links is None or name in links


BUILT_IN = (
    loads.Density,
    loads.Payload,
    loads.LineMass,
    loads.Wind,
    loads.TipForce,
    loads.PointMass,
    loads.PointForce,
)


def _point_loads(
    boom: boomkit.Boom, load: boomkit.Load, gravity: np.ndarray, case: object
) -> tuple[dict[str, list[tuple[float, np.ndarray]]], dict[str, np.ndarray]]:
    """Point loads (fraction of the span, force [N]) and forces per length [N/m], by link.

    The built-in kinds are read from their fields; a kind of the user's (one this
    module does not know) through its hooks' contributions, placed here on the members.
    """
    points: dict[str, list[tuple[float, np.ndarray]]] = {}
    lines: dict[str, np.ndarray] = {}
    links = boom.flex_links
    for term in load.terms:
        if isinstance(term, loads.PointMass | loads.PointForce):
            at = term.at
            if at.link is None:
                raise NotImplementedError("the FE peer places point loads at LINK:FRACTION only")
            force = (
                term.mass * gravity
                if isinstance(term, loads.PointMass)
                else np.asarray(term.force, dtype=float)
            )
            points.setdefault(at.link, []).append((float(at.fraction), force))
            continue
        if isinstance(term, BUILT_IN):
            continue
        ctx = case.context  # type: ignore[attr-defined]
        for c in [*term.masses(ctx), *term.forces(ctx)]:
            if isinstance(c, loads.MassPerLength):
                name = links[c.link].name
                lines[name] = lines.get(name, np.zeros(3)) + c.per_length * gravity
            elif isinstance(c, loads.ForcePerLength) and not c.normal:
                name = links[c.link].name
                lines[name] = lines.get(name, np.zeros(3)) + c.scale * np.asarray(c.vector)
            elif isinstance(c, loads.PointMassAt | loads.PointForceAt):
                link = next(f for f in links if f.joint_id == c.joint)
                fraction = round(float(np.asarray(c.point) @ link.axis) / link.length, 12)
                force = (
                    c.mass * gravity
                    if isinstance(c, loads.PointMassAt)
                    else np.asarray(c.force, dtype=float)
                )
                points.setdefault(link.name, []).append((fraction, force))
            else:
                raise NotImplementedError(f"the FE peer does not place {c!r}")
    return points, lines


def opensees_endpoint_displacement(
    boom: boomkit.Boom,
    q: np.ndarray,
    load: boomkit.Load | None = None,
    elements: int = ELEMENTS_PER_LINK,
    corotational: bool = False,
    steps: int = 10,
) -> np.ndarray:
    """Endpoint displacement [m] of an OpenSees frame of a boom (see :func:`opensees_solve`)."""
    return opensees_solve(boom, q, load, elements, corotational, steps).displacement


#: Per flexible link, its elements: (x of the element's first node, of its second [m],
#: the element's end forces in its local frame (N, Vy, Vz, T, My, Mz at each end), (12,)).
EndForces = dict[str, list[tuple[float, float, np.ndarray]]]


def opensees_max_stress(
    boom: boomkit.Boom,
    q: np.ndarray,
    load: boomkit.Load | None = None,
    elements: int = ELEMENTS_PER_LINK,
    corotational: bool = False,
    steps: int = 10,
) -> dict[str, tuple[float, float]]:
    """Per flexible link, the FE's largest |N|/A + |M|/W + |M_lat|/W_lat at element ends.

    The section properties of the link's ``<beam>`` or its stations at each element end,
    the moments from the elements' local end forces (local z is the joint axis: Mz
    luffing, My lateral).

    Returns:
        Link name: (largest stress [Pa], its distance from the joint [m]).
    """
    ends = opensees_solve(boom, q, load, elements, corotational, steps).ends
    out = {}
    for link in boom.flex_links:
        spec = link.spec
        best = (-1.0, 0.0)
        L = link.length

        def given(key: str, spec: BeamSpec = spec) -> bool:
            return spec.uniform_value(key) is not None or spec.profile(key) is not None

        for a, b, f in ends[link.name]:
            for x, end in ((a, f[:6]), (b, f[6:])):
                sigma = abs(end[5]) / float(spec.value_at("W", x / L))
                if given("W_lateral"):
                    sigma += abs(end[4]) / float(spec.value_at("W_lateral", x / L))
                if given("A"):
                    sigma += abs(end[0]) / float(spec.value_at("A", x / L))
                if sigma > best[0]:
                    best = (sigma, x)
        out[link.name] = best
    return out


def _global_dof(axis: np.ndarray) -> int:
    """The rotational DOF (4, 5, 6) of a joint axis along a base axis."""
    i = int(np.argmax(np.abs(axis)))
    if abs(abs(axis[i]) - 1.0) > 1e-9:
        raise NotImplementedError("the FE peer releases joints about base-frame axes only")
    return 4 + i


def opensees_solve(
    boom: boomkit.Boom,
    q: np.ndarray,
    load: boomkit.Load | None = None,
    elements: int = ELEMENTS_PER_LINK,
    corotational: bool = False,
    steps: int = 10,
) -> FEResult:
    """An OpenSees frame of a boom whose flexible links form a chain: endpoint, cylinders.

    Members are laid out by the rigid kinematics at ``q`` [rad], clamped at the first
    flexible joint, joints locked (consecutive links share a node). Every link carries
    its weight (URDF or load-case mass, distributed linearly as boomkit's load model
    states: matching the link's mass and centre of mass; following the area A(x) where
    stations give it); each element takes the stations' stiffnesses at its midpoint
    (pass enough ``elements`` for a tapered link); the load terms are read here,
    scopes included: each link's line masses and winds (on its side area), the point
    masses and point forces at their fractions of a span (a node there), and at the
    endpoint the masses riding on the last link (end hose), the payload and the tip
    force. All loads are dead loads: nodal forces fixed in the base frame (each
    element's uniform-load share, with the fixed-end moments of a consistent load
    vector). Luffing bending uses ``EI`` (the local x–y plane contains the joint
    normal), lateral bending ``EI_lateral``.

    Returns:
        The endpoint displacement [m], the cylinders' forces and every element's end
        forces (:data:`EndForces`).

    Drives (``<cylinder>``, ``<compliance>``): a driven joint is a pin, its two nodes
    tied in every DOF but the rotation about the joint axis (a base-frame axis here).
    A cylinder is a truss (corotational in the non-linear analysis) with EA/ℓ = K
    (:data:`RIGID` times the stiffest link's EA/L for a rigid one) between its
    attachments, each tied to the span node at its projection by a stiff offset
    element (or fixed, on a link that does not bend); a compliant joint's pin carries a
    rotational zeroLength spring of k about its axis.
    """
    load = load or boomkit.Load()
    state = boom.pose(q, load=load, allow_outside_limits=True)
    case = boom.engine(load).case
    gravity = case.gravity
    points, lines = _point_loads(boom, load, gravity, case)
    ops.wipe()
    ops.model("basic", "-ndm", 3, "-ndf", 6)
    nodal: dict[int, np.ndarray] = {}
    members: dict[str, list[tuple[int, float, float, np.ndarray]]] = {}
    node = 0
    element = 0
    transform = "Corotational" if corotational else "Linear"
    bm = boom.boom_model
    cylinders = {c.joint_id: c for c in bm.cylinders}
    springs = {c.joint_id: c.k for c in bm.compliances}
    # Where each cylinder end sits: (link joint id, fraction of its span, point in frame).
    ends: dict[int, list[float]] = {}
    for c in bm.cylinders:
        for j, point in ((c.joint_id, c.child_point), (c.parent_joint, c.parent_point)):
            link_of = next((t.link for t in case.tables if t.link.joint_id == j), None)
            if link_of is not None:
                at = float(np.clip(point @ link_of.axis / link_of.length, 0.0, 1.0))
                ends.setdefault(j, []).append(round(at, 12))
    flexible = {t.link.joint_id for t in case.tables}
    root = min(flexible)
    for j in [*cylinders, *springs]:
        if j not in flexible:
            raise NotImplementedError("the FE peer gives only joints of flexible links")
    for c in bm.cylinders:
        if c.parent_joint not in flexible and c.parent_joint >= root:
            raise NotImplementedError("the FE peer fixes a cylinder base only before the boom")
    span_nodes: dict[tuple[int, float], int] = {}
    stiffest = max(t.link.spec.EA / t.link.length for t in case.tables)
    stiffest = stiffest if np.isfinite(stiffest) else BIG * E
    for k, table in enumerate(case.tables):
        link = table.link
        oMj = state.oMi_rigid[link.joint_id]
        start = oMj[:3, 3]
        direction = oMj[:3, :3] @ link.axis
        lateral = oMj[:3, :3] @ link.jRb[:, 2]  # the joint axis, normal to the span
        j_id = link.joint_id
        if k == 0 or j_id in cylinders or j_id in springs:
            # A pin (or, for the first link, a clamp) at the joint.
            held = node
            if k == 0:
                ops.node(node, *start)
                ops.fix(node, 1, 1, 1, 1, 1, 1)
            if j_id in cylinders or j_id in springs:
                node += 1
                ops.node(node, *start)
                free = _global_dof(oMj[:3, :3] @ boom.boom_model.joint_axes[j_id - 1])
                ops.equalDOF(held, node, *[d for d in range(1, 7) if d != free])
                if j_id in springs:
                    spring = 100 + j_id
                    ops.uniaxialMaterial("Elastic", spring, springs[j_id])
                    ops.element(
                        "zeroLength", 10**6 + j_id, held, node, "-mat", spring, "-dir", free
                    )
        spec = link.spec
        # Local z along the joint axis: bending in the local x–y plane (Iz) is luffing.
        ops.geomTransf(transform, k + 1, *lateral)
        L = link.length
        mass, sc = table.spread_mass, table.spread_com
        # The own weight as a linear load with the link's mass and axial centre of mass
        # or, where stations give the area, following A(x) mixed with a uniform share
        # (a line mass) to keep that centre.
        root, tip = (4.0 - 6.0 * sc / L) * mass / L, (6.0 * sc / L - 2.0) * mass / L
        weight_at = None
        if spec.tapered("A"):
            knots = np.unique(np.concatenate([[0.0, 1.0], spec.profile("A")[0]]))
            fine = np.linspace(0.0, 1.0, 20001)
            a_fine = spec.value_at("A", np.unique(np.concatenate([fine, knots])))
            f_fine = np.unique(np.concatenate([fine, knots]))
            mean = np.trapezoid(a_fine, f_fine)
            centre = np.trapezoid(a_fine * f_fine, f_fine) / mean
            share = 1.0 if abs(centre - 0.5) < 1e-9 else (sc / L - 0.5) / (centre - 0.5)
            share = min(max(share, 0.0), 1.0)

            weight_at = (share, mean)

        line_mass = sum(t.per_length for t in load.of(loads.LineMass) if _in_scope(t, link.name))
        normal_wind = np.zeros(3)
        for wind_term in load.of(loads.Wind):
            if _in_scope(wind_term, link.name):
                wind = wind_term.pressure * np.asarray(wind_term.direction)
                normal_wind += (wind - (wind @ direction) * direction) * (link.side_area / L)
        here = points.get(link.name, [])
        stations = sorted(
            {
                *np.linspace(0.0, 1.0, elements + 1).round(12),
                *(f for f, _ in here),
                *ends.get(j_id, []),
            }
        )
        first = node
        for fraction in ends.get(j_id, []):
            span_nodes[(j_id, fraction)] = first + stations.index(fraction)
        for a, b in zip(stations[:-1], stations[1:], strict=True):
            step = (b - a) * L
            ops.node(node + 1, *(start + b * L * direction))
            middle = (a + b) / 2.0
            # Each element takes the stations' properties at its midpoint.
            EA, GJ, EI, EI_lateral = (
                float(spec.value_at(key, middle)) for key in ("EA", "GJ", "EI", "EI_lateral")
            )
            area = EA / E if np.isfinite(EA) else BIG
            torsion = GJ / (E / 2.6) if np.isfinite(GJ) else BIG
            ops.element(
                "elasticBeamColumn",
                element,
                node,
                node + 1,
                area,
                E,
                E / 2.6,
                torsion,
                EI_lateral / E,
                EI / E,
                k + 1,
            )
            if weight_at is None:
                own = root + (tip - root) * middle
            else:
                share, mean = weight_at
                own = mass / L * (share * float(spec.value_at("A", middle)) / mean + 1.0 - share)
            w = (own + line_mass) * gravity + normal_wind
            w = w + lines.get(link.name, np.zeros(3))
            end_moment = step * step / 12.0 * np.cross(direction, w)
            # The element's fixed-end forces under its line load, in its (rigid) local
            # axes: OpenSees' end forces of an element loaded only at its nodes leave them
            # out (the element's share of the line load is the nodes').
            axes = np.array([direction, np.cross(lateral, direction), lateral])
            fixed = np.concatenate(
                [
                    axes @ (-w * step / 2),
                    axes @ -end_moment,
                    axes @ (-w * step / 2),
                    axes @ end_moment,
                ]
            )
            members.setdefault(link.name, []).append((element, a * L, b * L, fixed))
            for nid, sign in ((node, 1.0), (node + 1, -1.0)):
                share = nodal.setdefault(nid, np.zeros(6))
                share[:3] += w * step / 2.0
                share[3:] += sign * end_moment
            node += 1
            element += 1
        for fraction, force in here:
            at = first + stations.index(fraction)
            nodal.setdefault(at, np.zeros(6))[:3] += force
    last = case.tables[-1].link
    riding = sum(
        boom.link_mass(f.name)
        for f in boom.model.frames
        if f.parentJoint == last.joint_id
        and f.name != last.name
        and f.name in boom.boom_model.links
    )
    tip_load = nodal.setdefault(node, np.zeros(6))
    tip_load[:3] += (riding + load.payload) * gravity + np.asarray(load.tip_force)
    forces = _cylinders(
        boom, state, case, span_nodes, node, element, transform, stiffest, corotational
    )
    ops.timeSeries("Linear", 1)
    ops.pattern("Plain", 1, 1)
    for nid, value in nodal.items():
        if nid != 0:
            ops.load(nid, *value)
    ops.system("BandGeneral")
    ops.numberer("RCM")
    ops.constraints("Transformation" if forces else "Plain")
    if corotational:
        ops.test("NormDispIncr", 1e-12, 50)
        ops.algorithm("Newton")
        ops.integrator("LoadControl", 1.0 / steps)
        ops.analysis("Static")
        status = ops.analyze(steps)
    else:
        ops.integrator("LoadControl", 1.0)
        ops.algorithm("Linear")
        ops.analysis("Static")
        status = ops.analyze(1)
    if status != 0:
        raise RuntimeError("OpenSees analysis failed")
    out = np.array(ops.nodeDisp(node)[:3])
    # The forces the nodes exert on each element, in its local (for the corotational
    # transformation, its deformed chord's) frame: at the first node they are the
    # internal forces of the loads outboard of that section, at the second minus them.
    ends: EndForces = {
        name: [
            (a, b, (np.array(ops.eleResponse(e, "localForce")) + fixed) * np.repeat([1.0, -1.0], 6))
            for e, a, b, fixed in items
        ]
        for name, items in members.items()
    }
    cylinder_forces = {name: f() for name, f in forces.items()}
    ops.wipe()
    return FEResult(out, cylinder_forces, ends)


def _cylinders(
    boom: boomkit.Boom,
    state: boomkit.PoseState,
    case: object,
    span_nodes: dict[tuple[int, float], int],
    node: int,
    element: int,
    transform: str,
    stiffest: float,
    corotational: bool,
) -> dict[str, object]:
    """Each cylinder's truss and offsets; by joint, a function reading its force."""
    out: dict[str, object] = {}
    tables = case.tables  # type: ignore[attr-defined]
    tag = 1000
    for m, c in enumerate(boom.boom_model.cylinders):
        ends = []
        for j, point in ((c.parent_joint, c.parent_point), (c.joint_id, c.child_point)):
            place = state.oMi_rigid[j]
            where = place[:3, :3] @ point + place[:3, 3]
            node += 1
            ops.node(node, *where)
            link = next((t.link for t in tables if t.link.joint_id == j), None)
            if link is None:
                ops.fix(node, 1, 1, 1, 1, 1, 1)  # on a link that does not bend
            else:
                at = round(float(np.clip(point @ link.axis / link.length, 0.0, 1.0)), 12)
                on = span_nodes[(j, at)]
                offset = where - np.array(ops.nodeCoord(on))
                # A stiff offset from the span node to the attachment.
                length = float(np.linalg.norm(offset))
                if length < 1e-9:
                    ends.append(on)
                    continue
                spec = link.spec
                ei = RIGID * max(spec.EI, spec.EI_lateral)
                ea = RIGID * stiffest * length
                tag += 1
                normal = place[:3, :3] @ link.jRb[:, 2]
                if abs(normal @ offset) > 0.99 * length:
                    normal = place[:3, :3] @ link.axis
                ops.geomTransf(transform, tag, *np.cross(offset, np.cross(normal, offset)))
                element += 1
                ops.element(
                    "elasticBeamColumn",
                    element,
                    on,
                    node,
                    ea / E,
                    E,
                    E / 2.6,
                    ei / E,
                    ei / E,
                    ei / E,
                    tag,
                )
            ends.append(node)
        a, b = ends
        xa, xb = np.array(ops.nodeCoord(a)), np.array(ops.nodeCoord(b))
        length0 = float(np.linalg.norm(xb - xa))
        stiffness = c.stiffness if np.isfinite(c.stiffness) else RIGID * stiffest
        ops.uniaxialMaterial("Elastic", 2000 + m, E)
        element += 1
        kind = "corotTruss" if corotational else "Truss"
        ops.element(kind, element, a, b, stiffness * length0 / E, 2000 + m)
        d0 = (xb - xa) / length0

        def force(a=a, b=b, xa=xa, xb=xb, d0=d0, length0=length0, k=stiffness) -> float:
            ua, ub = np.array(ops.nodeDisp(a)[:3]), np.array(ops.nodeDisp(b)[:3])
            if corotational:
                return float(-k * (np.linalg.norm(xb + ub - xa - ua) - length0))
            return float(-k * (d0 @ (ub - ua)))

        out[c.joint] = force
    return out
