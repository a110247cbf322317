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
