"""An independent 3D frame model of a serial boom in OpenSees, shared by tests and bench.

OpenSeesPy (``openseespy`` on PyPI; its Linux wheel needs Debian's ``libblas3`` and
``liblapack3``) is a second FE peer beside PyNite and a faster one: elastic
beam-column elements with a linear geometric transformation here, the corotational
one where geometric non-linearity is wanted.
"""

from __future__ import annotations

import numpy as np
import openseespy.opensees as ops

import boomkit

E = 2.06e11  # [Pa], only to turn stiffnesses into FE section properties
ELEMENTS_PER_LINK = 8
BIG = 1e6  # section property standing in for "rigid" (EA, GJ given as inf)


def opensees_endpoint_displacement(
    boom: boomkit.Boom,
    q: np.ndarray,
    load: boomkit.Load | None = None,
    elements: int = ELEMENTS_PER_LINK,
) -> np.ndarray:
    """Endpoint displacement [m] of an OpenSees frame of a boom whose flexible links form a chain.

    Members are laid out by the rigid kinematics at ``q`` [rad], clamped at the first
    flexible joint, joints locked (consecutive links share a node); every link carries
    its weight (URDF or load-case mass, spread uniformly) and the line mass as a uniform
    load, the masses riding on the last link (end hose, payload) and the tip force act at
    the endpoint. Luffing bending uses ``EI`` (the local y–x plane contains the joint
    normal), lateral bending ``EI_lateral``.
    """
    load = load or boomkit.Load()
    state = boom.pose(q, load=load, allow_outside_limits=True)
    case = boom.engine(load).case
    gravity = case.gravity
    ops.wipe()
    ops.model("basic", "-ndm", 3, "-ndf", 6)
    ops.timeSeries("Linear", 1)
    ops.pattern("Plain", 1, 1)
    node = 0
    element = 0
    for k, table in enumerate(case.tables):
        link = table.link
        oMj = state.oMi_rigid[link.joint_id]
        start = oMj[:3, 3]
        direction = oMj[:3, :3] @ link.axis
        lateral = oMj[:3, :3] @ link.jRb[:, 2]  # the joint axis, normal to the span
        if k == 0:
            ops.node(node, *start)
            ops.fix(node, 1, 1, 1, 1, 1, 1)
        spec = link.spec
        area = spec.EA / E if np.isfinite(spec.EA) else BIG
        torsion = spec.GJ / (E / 2.6) if np.isfinite(spec.GJ) else BIG
        # Local z along the joint axis: bending in the local x–y plane (Iz) is luffing.
        ops.geomTransf("Linear", k + 1, *lateral)
        per_length = (table.spread_mass / link.length + table.line_mass) * gravity
        local_y = np.cross(lateral, direction)
        step = link.length / elements
        for e in range(elements):
            ops.node(node + 1, *(start + (e + 1) * step * direction))
            ops.element(
                "elasticBeamColumn",
                element,
                node,
                node + 1,
                area,
                E,
                E / 2.6,
                torsion,
                spec.EI_lateral / E,
                spec.EI / E,
                k + 1,
            )
            ops.eleLoad(
                "-ele",
                element,
                "-type",
                "-beamUniform",
                float(per_length @ local_y),
                float(per_length @ lateral),
                float(per_length @ direction),
            )
            node += 1
            element += 1
    tip = case.tables[-1].point_masses.sum() * gravity + np.asarray(load.tip_force)
    ops.load(node, *tip, 0.0, 0.0, 0.0)
    ops.system("BandGeneral")
    ops.numberer("RCM")
    ops.constraints("Plain")
    ops.integrator("LoadControl", 1.0)
    ops.algorithm("Linear")
    ops.analysis("Static")
    if ops.analyze(1) != 0:
        raise RuntimeError("OpenSees analysis failed")
    out = np.array(ops.nodeDisp(node)[:3])
    ops.wipe()
    return out
