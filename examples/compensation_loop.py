"""Compensation in a control loop: the joint commands for a boom slowly raised under load.

Each cycle asks, for the pose the operator wants, which angles to command so that the
bent boom's endpoint lands where the rigid kinematics puts it. Run from the repository's
root: ``python examples/compensation_loop.py``.
"""

import numpy as np

import boomkit

boom = boomkit.load("urdf/boom_24m_3r.urdf")
concrete = boomkit.Load(line_mass=29.5)  # a full DN125 pipeline [kg/m]

print("  j1 [°]  deviation [mm]  paper left [mm]  exact left [mm]  Δj1, Δj2, Δj3 [mdeg]")
for j1 in np.linspace(5, 65, 7):
    q = np.radians([0, j1, -30, 10])
    exact = boom.compensate(q, "exact", load=concrete)
    paper = boom.compensate(q, "paper", load=concrete)
    deviation = boom.pose(q, load=concrete).deviation
    dq = ", ".join(f"{d:6.1f}" for d in np.degrees(exact.dq[1:]) * 1000)
    print(
        f"{j1:8.1f} {deviation * 1000:15.1f} {paper.residual * 1000:16.1f}"
        f" {exact.residual * 1000:16.6f}  {dq}"
    )
