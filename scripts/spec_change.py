"""The bundled 36 m and 52 m booms against the uniform, moment-driven booms they replaced.

Run inside the venv: ``.venv/bin/python scripts/spec_change.py``. Prints one markdown row
per boom and pose: the endpoint deviation of the boom as bundled before (uniform boxes,
every joint held by a pure moment: ``tests/data/legacy/``) and as bundled now (tapered
boxes, luffing joints driven by compliant hydraulic cylinders), and the change.
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

import boomkit

ROOT = Path(__file__).resolve().parents[1]

#: Poses [°] of each boom (the slew first): extended horizontal, raised, folded.
POSES = {
    "boom_36m_4r": [(0, 0, 0, 0, 0), (0, 45, -10, -10, -10), (0, 80, -150, -120, -60)],
    "boom_52m_5rz": [(0, 0, 0, 0, 0, 0), (0, 45, -10, -10, -10, -10), (0, 80, -150, 90, -90, -60)],
}


def main() -> int:
    """Print the table."""
    print(
        "| boom | θ1, θ2, … [°] | uniform, moment-driven [mm] | tapered, cylinders [mm] "
        "| change [mm] | of which the cylinders' oil [mm] |"
    )
    print("|---|---|---:|---:|---:|---:|")
    for name, poses in POSES.items():
        old = boomkit.load(ROOT / "tests" / "data" / "legacy" / f"{name}_uniform.urdf")
        new = boomkit.load(ROOT / "urdf" / f"{name}.urdf")
        for q_deg in poses:
            q = np.radians(q_deg)
            before = old.pose(q).deviation
            state = new.pose(q)
            oil = np.linalg.norm(
                state.deviation_vector - new.pose(q, rigid_drives=True).deviation_vector
            )
            angles = ", ".join(f"{a:g}" for a in q_deg[1:])
            print(
                f"| {name} | {angles} | {before * 1e3:.1f} | {state.deviation * 1e3:.1f} | "
                f"{(state.deviation - before) * 1e3:+.1f} | {oil * 1e3:.1f} |"
            )
    return 0


if __name__ == "__main__":
    sys.exit(main())
