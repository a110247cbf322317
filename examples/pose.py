"""One pose of the paper's 24 m boom: where the endpoint really is, and what holds it.

Run from the repository's root: ``python examples/pose.py``.
"""

import numpy as np

import boomkit

boom = boomkit.load("urdf/boom_24m_3r.urdf")
q = np.radians([0, 5, -5, 35])  # slew, j1, j2, j3 [rad]
state = boom.pose(q, load=boomkit.Load(payload=200.0))  # a 200 kg end hose

print(f"boom: {boom.urdf_path.name}, joints {', '.join(boom.joint_names)}")
print("rigid endpoint     [m]:", np.round(state.endpoint_rigid, 4))
print("deflected endpoint [m]:", np.round(state.endpoint_deflected, 4))
print(f"deviation: {state.deviation * 1000:.1f} mm")
for link in state.links:
    sag = -link.elastic_tip_displacement[2] * 1000
    print(f"  {link.name}: own tip deflection {sag:6.1f} mm down, {link.length:.3f} m long")
torques = ", ".join(f"{t / 1000:.1f}" for t in state.gravity_torque)
print(f"gravity torques [kN·m]: {torques}")
