"""A pose study to a table: the paper's 216-pose grid, deviation and compensation per pose.

``Boom.study`` answers many poses at once as arrays; pandas (when installed) makes a
DataFrame of them. Run from the repository's root: ``python examples/study_dataframe.py``.
"""

import itertools

import numpy as np

import boomkit

boom = boomkit.load("urdf/boom_24m_3r.urdf")
grid = itertools.product(
    [5, 21, 37, 53, 69, 85], [-175, -141, -107, -73, -39, -5], [-175, -133, -91, -49, -7, 35]
)
q = np.radians([(0.0, *angles) for angles in grid])  # (216, 4) [rad]
arrays, comps = boom.study(q, load=boomkit.Load(density=7000), methods=("paper", "exact"))
deviation = np.linalg.norm(arrays.endpoint_deflected - arrays.endpoint_rigid, axis=1)

columns = {
    **{f"{name}_deg": np.degrees(q[:, k]) for k, name in enumerate(boom.joint_names)},
    "deviation_mm": deviation * 1000,
    "paper_residual_mm": comps["paper"].residual * 1000,
    "exact_residual_mm": comps["exact"].residual * 1000,
}
try:
    import pandas as pd
except ImportError:  # the table without pandas: the same columns as numpy arrays
    pd = None
print(f"{len(q)} poses, {len(columns)} columns")
if pd is not None:
    frame = pd.DataFrame(columns)
    print(frame.sort_values("deviation_mm", ascending=False).head(5).round(2).to_string())
else:
    print("pandas is not installed (pip install pandas); the largest deviations from numpy:")
    order = np.argsort(-columns["deviation_mm"])[:5]
    print(" ".join(f"{name:>17}" for name in columns))
    for i in order:
        print(" ".join(f"{values[i]:17.2f}" for values in columns.values()))
print(f"largest deviation {deviation.max() * 1000:.1f} mm")
print(f"paper's method leaves {comps['paper'].residual.max() * 1000:.1f} mm at most")
print(f"exact compensation leaves {comps['exact'].residual.max() * 1e6:.3f} µm at most")
