"""Tip control: joint commands for a point, then for a line of points, on the bent boom.

Run from the repository's root: ``python examples/reach_and_path.py``.
"""

import numpy as np

import boomkit

boom = boomkit.load("urdf/boom_24m_3r.urdf")
concrete = boomkit.Load(line_mass=29.5)

target = boom.reach([15.0, 2.0, 8.0], load=concrete)
print("command [°]:", np.round(np.degrees(target.q_command), 4))
print("rigid IK [°]:", np.round(np.degrees(target.rigid_q), 4))
print(f"bent endpoint misses the target by {target.residual * 1000:.6f} mm")
print(f"the rigid IK's angles would miss by {target.rigid_miss * 1000:.1f} mm")

path = boom.path([[15, -3, 8], [15, 3, 8], [11, 3, 4]], step=0.1, load=concrete)
print(f"path: {len(path.s)} samples over {path.s[-1]:.3f} m, stopped: {path.stopped or 'no'}")
print(
    f"worst miss along it {path.miss.max() * 1000:.6f} mm;"
    f" rigid IK up to {path.rigid_miss.max() * 1000:.1f} mm"
)
steps = np.degrees(np.abs(path.dq)).max(axis=0)
print(
    "largest step per joint [°]:",
    ", ".join(f"{n} {s:.3f}" for n, s in zip(boom.joint_names, steps, strict=True)),
)
