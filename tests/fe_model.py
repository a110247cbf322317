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
    case = boom.case(load).statics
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
