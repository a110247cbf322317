"""An independent FE frame model of the 24m-3R boom (PyNiteFEA), shared by tests and bench."""

from __future__ import annotations

import numpy as np
from Pynite import FEModel3D

import boomkit

G = 9.81  # [m/s²]
E = 2.06e11  # [Pa], only to turn stiffnesses into FE section properties
ELEMENTS_PER_LINK = 8


def fe_endpoint_displacement(
    boom: boomkit.Boom, q_deg: tuple[float, ...], density: float = 7000.0, payload: float = 0.0
) -> np.ndarray:
    """Endpoint displacement [m] of a PyNite frame model of the boom with its joints locked.

    The links are straight members laid out by the paper's closed-form kinematics,
    clamped at joint 1, sharing nodes at the joints (locked joints), and loaded by
    their self-weight ρ·A·g per metre as a distributed load, plus the payload at the tip.
    """
    t0, t1, t2, t3 = np.radians(q_deg)
    fe = FEModel3D()
    fe.add_material("steel", E, E / 2.6, 0.3, 0.0)
    node = "n0"
    fe.add_node(node, 0.0, 0.0, 0.0)
    fe.def_support(node, True, True, True, True, True, True)
    point = np.zeros(3)
    phi = 0.0
    for k, (link, dphi) in enumerate(zip(boom.flex_links, (t1, t2, t3), strict=True)):
        phi += dphi
        direction = np.array([np.cos(t0) * np.cos(phi), np.sin(t0) * np.cos(phi), np.sin(phi)])
        spec = link.spec
        # In-plane gravity bends about the joint axis only: both FE inertias carry EI.
        fe.add_section(f"s{k}", spec.EA / E, spec.EI / E, spec.EI / E, 1.0)
        w = density * spec.A * G  # [N/m]
        step = link.length / ELEMENTS_PER_LINK
        for e in range(ELEMENTS_PER_LINK):
            nxt = f"n{k}_{e + 1}"
            point = point + step * direction
            fe.add_node(nxt, *point)
            fe.add_member(f"m{k}_{e}", node, nxt, "steel", f"s{k}")
            fe.add_member_dist_load(f"m{k}_{e}", "FZ", -w, -w)
            node = nxt
    if payload:
        fe.add_node_load(node, "FZ", -payload * G)
    fe.analyze_linear(check_stability=False)
    tip = fe.nodes[node]
    return np.array([tip.DX["Combo 1"], tip.DY["Combo 1"], tip.DZ["Combo 1"]])


def fe_boom_displacement(boom: boomkit.Boom, q: np.ndarray, load: boomkit.Load) -> np.ndarray:
    """Endpoint displacement [m] of a PyNite frame model of any serial boom, in both planes.

    For booms whose flexible links follow one another along a chain in the base x–z
    plane (θ0 = 0): members laid out by the rigid kinematics, clamped at the first
    flexible joint, joints locked; per link its weight (URDF or load-case mass, uniform)
    and the wind on its side area as distributed loads, masses at the endpoint (end
    hose, payload) and the tip force as nodal loads. PyNite bends a member lying in the
    x–z plane about its local y axis under in-plane loads: Iy carries EI (luffing), Iz
    carries EI_lateral, J the torsion constant.
    """
    state = boom.pose(q, load=load, allow_outside_limits=True)
    case = boom.engine(load).case
    gravity = case.gravity
    fe = FEModel3D()
    fe.add_material("steel", E, E / 2.6, 0.3, 0.0)
    big = 1e6
    node = None
    for k, (table, item) in enumerate(zip(case.tables, state.links, strict=True)):
        link = table.link
        oMj = state.oMi_rigid[link.joint_id]
        start = oMj[:3, 3]
        direction = oMj[:3, :3] @ link.axis
        if node is None:
            node = "n0"
            fe.add_node(node, *start)
            fe.def_support(node, True, True, True, True, True, True)
        spec = link.spec
        area = spec.EA / E if np.isfinite(spec.EA) else big
        torsion = spec.GJ / (E / 2.6) if np.isfinite(spec.GJ) else big
        fe.add_section(f"s{k}", area, spec.EI / E, spec.EI_lateral / E, torsion)
        per_length = (table.spread_mass / link.length + table.line_mass) * gravity
        if load.wind_pressure > 0:
            wind = load.wind_pressure * np.asarray(load.wind_direction)
            per_length = per_length + (wind - (wind @ direction) * direction) * (
                link.side_area / link.length
            )
        step = link.length / ELEMENTS_PER_LINK
        point = start
        for e in range(ELEMENTS_PER_LINK):
            nxt = f"n{k}_{e + 1}"
            point = point + step * direction
            fe.add_node(nxt, *point)
            fe.add_member(f"m{k}_{e}", node, nxt, "steel", f"s{k}")
            for axis_name, w in zip(("FX", "FY", "FZ"), per_length, strict=True):
                if w:
                    fe.add_member_dist_load(f"m{k}_{e}", axis_name, w, w)
            node = nxt
        del item
    tip_mass = sum(table.point_masses.sum() for table in case.tables[-1:])
    tip = tip_mass * gravity + np.asarray(load.tip_force)
    for axis_name, f in zip(("FX", "FY", "FZ"), tip, strict=True):
        if f:
            fe.add_node_load(node, axis_name, f)
    fe.analyze_linear(check_stability=False)
    end = fe.nodes[node]
    return np.array([end.DX["Combo 1"], end.DY["Combo 1"], end.DZ["Combo 1"]])


STIFF_RATIO = 1e5  # stiff members (rigid links, locked joints) this many times the stiffest beam


def fe_tree_displacement(
    boom: boomkit.Boom,
    q: np.ndarray,
    load: boomkit.Load | None = None,
    frame: str | None = None,
) -> np.ndarray:
    """Endpoint displacement [m] of a PyNite frame model of any URDF tree, joints locked.

    The model is built from the rigid pose alone: every flexible link is a chain of
    members along its span (isotropic section: the side file gives EI = EI_lateral),
    rigid links, joint offsets and arms to centres of mass are very stiff members, the
    base is clamped. The loads are the URDF's weights, placed as boomkit's load model
    states (a flexible link's own mass spread linearly when its centre of mass is in
    the middle third of the span, the offset of that centre from the span as a moment;
    every other mass a point load at its centre of mass), plus the payload. The load
    transfer through the tree and the beam mechanics are the FE model's own.
    """
    load = load or boomkit.Load()
    state = boom.pose(q, load=load, frame=frame, allow_outside_limits=True)
    case = boom.engine(load, frame).case
    model = case.model
    gravity = case.gravity
    fe = FEModel3D()
    fe.add_material("steel", E, E / 2.6, 0.3, 0.0)
    # Stiff enough to be rigid, not so stiff that the solve loses the beams' precision.
    stiff = STIFF_RATIO * max(t.link.spec.EI for t in case.tables)
    fe.add_section("stiff", stiff / E, stiff / E, stiff / E, stiff / E)
    nodes: list[tuple[str, np.ndarray]] = []
    # Points closer than this share a node: a very stiff member a few micrometres long
    # would ruin the conditioning of the solve.
    merge = 1e-3 * max(item.length for item in state.links)

    def node_at(point: np.ndarray) -> str:
        for name, where in nodes:
            if np.linalg.norm(where - point) < merge:
                return name
        name = f"n{len(nodes)}"
        fe.add_node(name, *point)
        nodes.append((name, np.array(point, dtype=float)))
        return name

    members = [0]

    def member(a: str, b: str, section: str) -> str:
        if a == b:
            return ""
        members[0] += 1
        name = f"m{members[0]}"
        fe.add_member(name, a, b, "steel", section)
        return name

    oMi = state.oMi_rigid
    base = node_at(oMi[1][:3, 3])
    fe.def_support(base, True, True, True, True, True, True)
    tables = {t.link.joint_id: (t, item) for t, item in zip(case.tables, state.links, strict=True)}

    def anchor(joint: int, point_local: np.ndarray) -> str:
        """The node where something rigidly attached to ``joint``'s body at a point sits."""
        if joint == 0:
            return base
        world = oMi[joint][:3, :3] @ point_local + oMi[joint][:3, 3]
        if joint in tables:
            t, item = tables[joint]
            s = float(np.clip(point_local @ t.link.axis, 0.0, item.length))
            station = oMi[joint][:3, :3] @ (s * t.link.axis) + oMi[joint][:3, 3]
            start = node_at(station)
        else:
            start = node_at(oMi[joint][:3, 3])
        end = node_at(world)
        member(start, end, "stiff")
        return end

    def point_load(node: str, force: np.ndarray) -> None:
        for axis_name, f in zip(("FX", "FY", "FZ"), force, strict=True):
            if f:
                fe.add_node_load(node, axis_name, float(f))

    # Spans of the flexible links, with a node at every station something attaches to.
    for joint, (t, item) in tables.items():
        link, span = t.link, item.length
        stations = set(np.linspace(0.0, span, ELEMENTS_PER_LINK + 1).round(12))
        stations.add(round(float(np.clip(t.spread_com, 0.0, span)), 12))
        for c in t.child_joints:
            stations.add(
                round(float(np.clip(model.jointPlacements[c].translation @ link.axis, 0, span)), 12)
            )
        for f in model.frames:
            if f.parentJoint == joint:
                stations.add(
                    round(float(np.clip(f.placement.translation @ link.axis, 0, span)), 12)
                )
        for p in t.point_positions:
            stations.add(round(float(np.clip(p @ link.axis, 0.0, span)), 12))
        spec = link.spec
        fe.add_section(
            link.name,
            spec.EA / E if np.isfinite(spec.EA) else stiff / E,
            spec.EI / E,
            spec.EI / E,
            spec.GJ / (E / 2.6) if np.isfinite(spec.GJ) else stiff / E,
        )
        rot, origin = oMi[joint][:3, :3], oMi[joint][:3, 3]
        ordered = sorted(stations)
        weight = t.spread_mass * gravity
        sc = t.spread_com
        linear = t.spread_mass > 0 and span / 3 <= sc <= 2 * span / 3
        q0 = (4 - 6 * sc / span) * weight / span if linear else np.zeros(3)
        q1 = (6 * sc / span - 2) * weight / span if linear else np.zeros(3)
        q0 = q0 + t.line_mass * gravity
        q1 = q1 + t.line_mass * gravity
        for a, b in zip(ordered[:-1], ordered[1:], strict=True):
            na = node_at(rot @ (a * link.axis) + origin)
            nb = node_at(rot @ (b * link.axis) + origin)
            name = member(na, nb, link.name)
            wa, wb = q0 + (q1 - q0) * a / span, q0 + (q1 - q0) * b / span
            for k, axis_name in enumerate(("FX", "FY", "FZ")):
                if wa[k] or wb[k]:
                    fe.add_member_dist_load(name, axis_name, float(wa[k]), float(wb[k]))
        if t.spread_mass > 0:
            if linear:
                if np.any(t.spread_offset):
                    moment = np.cross(rot @ t.spread_offset, weight)
                    node = node_at(rot @ (sc * link.axis) + origin)
                    for axis_name, value in zip(("MX", "MY", "MZ"), moment, strict=True):
                        if value:
                            fe.add_node_load(node, axis_name, float(value))
            else:
                point_load(anchor(joint, sc * link.axis + t.spread_offset), weight)
        for mass, p in zip(t.point_masses, t.point_positions, strict=True):
            point_load(anchor(joint, p), mass * gravity)
    # Joints: each child joint's origin rides on its parent's body.
    for c in range(1, model.njoints):
        parent = model.parents[c]
        start = anchor(parent, np.array(model.jointPlacements[c].translation))
        member(start, node_at(oMi[c][:3, 3]), "stiff")
    # Bodies without a beam: their masses at their centres of mass.
    for j in range(1, model.njoints):
        if j in tables:
            continue
        inertia = model.inertias[j]
        if inertia.mass > 0:
            point_load(anchor(j, np.array(inertia.lever)), inertia.mass * gravity)
    frame = model.frames[case.frame_id]
    tip = anchor(frame.parentJoint, np.array(frame.placement.translation))
    fe.analyze_linear(check_stability=False)
    end = fe.nodes[tip]
    return np.array([end.DX["Combo 1"], end.DY["Combo 1"], end.DZ["Combo 1"]])
