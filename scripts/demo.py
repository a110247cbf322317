"""The paper's six orientations of the 24m-3R boom: rigid and deflected endpoint.

Run with ``scripts/demo.sh`` (or ``python scripts/demo.py`` inside the venv).
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

import boomkit
from boomkit.study import PAPER_ORIENTATIONS as PAPER_POSES

ROOT = Path(__file__).resolve().parents[1]


def main() -> int:
    """Print the table; return the exit status."""
    boom = boomkit.load(ROOT / "urdf" / "boom_24m_3r.urdf")
    print(f"{boom.urdf_path.name}: self-weight at the URDF masses (7000 kg/m³ equivalent density)")
    print(
        f"{'θ1, θ2, θ3 [°]':<17} {'rigid x, z [mm]':>19} {'deflected x, z [mm]':>21} "
        f"{'deviation [mm]':>15}"
    )
    for pose in PAPER_POSES:
        state = boom.pose(np.radians((0, *pose)))
        r, d = state.endpoint_rigid * 1000, state.endpoint_deflected * 1000
        print(
            f"{str(pose):<17} {r[0]:>9.1f} {r[2]:>9.1f} {d[0]:>10.1f} {d[2]:>10.1f} "
            f"{state.deviation * 1000:>15.1f}"
        )
    print("paper (ANSYS): 177 mm before compensation at (5, -5, 35)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
