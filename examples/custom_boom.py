"""A boom of your own: a spec (``examples/my_boom.toml``) to a URDF, then a pose of it.

Run from the repository's root: ``python examples/custom_boom.py``.
"""

import tempfile
from pathlib import Path

import numpy as np

import boomkit

spec = boomkit.read_spec("examples/my_boom.toml")
with tempfile.TemporaryDirectory() as folder:
    boom = boomkit.make_urdf(spec, Path(folder) / "my_boom.urdf")  # written, then loaded back
    info = boom.describe().to_dict()
    print(
        f"{spec.name}: {len(boom.joint_names)} joints, links",
        ", ".join(link.name for link in boom.flex_links),
    )
    print(f"total mass {info['total_mass']:.1f} kg")
    straight = boom.pose(np.zeros(len(boom.joint_names)))
    print(f"extended and horizontal: sags {straight.deviation * 1000:.1f} mm")
    raised = boom.pose(np.radians([0, 30, -60, -30]), load=boomkit.Load(line_mass=29.5))
    print(f"at (30°, -60°, -30°) with concrete: deviation {raised.deviation * 1000:.1f} mm")
