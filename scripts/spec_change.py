"""The bundled 36 m and 52 m booms against the uniform, moment-driven booms they replaced.

Run inside the venv: ``.venv/bin/python scripts/spec_change.py``. Prints one markdown row
per boom and pose: the endpoint deviation of the boom as bundled before (uniform boxes,
every joint held by a pure moment: ``tests/data/legacy/``) and as bundled now (tapered
boxes, boom 1 driven by a cylinder, the knuckles compliant through their linkages), the
change, and the oil's share: how far the endpoint moves against a copy of today's URDF
whose cylinder is rigid and whose joints are not compliant (``stiffness`` and
``<compliance>`` removed), written to a temporary folder.
"""

from __future__ import annotations

import re
import sys
import tempfile
from pathlib import Path

import numpy as np

import boomkit

ROOT = Path(__file__).resolve().parents[1]

#: Poses [°] of each boom (the slew first): extended horizontal, raised, folded.
POSES = {
    "boom_36m_4r": [(0, 0, 0, 0, 0), (0, 45, -10, -10, -10), (0, 80, -150, -120, -60)],
    "boom_52m_5rz": [(0, 0, 0, 0, 0, 0), (0, 45, -10, -10, -10, -10), (0, 80, -150, 90, -90, -60)],
}


def without_oil(urdf: Path, folder: Path) -> Path:
    """A copy of ``urdf`` with rigid cylinders and no joint compliance, in ``folder``."""
    text = urdf.read_text(encoding="utf-8")
    text = re.sub(r'(<cylinder\b[^>]*?)\s+stiffness="[^"]*"', r"\1", text)
    text = re.sub(r"[ \t]*<compliance\b[^>]*/>\n?", "", text)
    out = folder / urdf.name
    out.write_text(text, encoding="utf-8")
    return out


def main() -> int:
    """Print the table."""
    print(
        "| boom | θ1, θ2, … [°] | uniform, moment-driven [mm] | tapered, cylinders [mm] "
        "| change [mm] | of which the oil [mm] |"
    )
    print("|---|---|---:|---:|---:|---:|")
    with tempfile.TemporaryDirectory(prefix="boomkit-spec-change-") as folder:
        for name, poses in POSES.items():
            old = boomkit.load(ROOT / "tests" / "data" / "legacy" / f"{name}_uniform.urdf")
            urdf = ROOT / "urdf" / f"{name}.urdf"
            new = boomkit.load(urdf)
            rigid = boomkit.load(without_oil(urdf, Path(folder)))
            for q_deg in poses:
                q = np.radians(q_deg)
                before = old.pose(q).deviation
                state = new.pose(q)
                oil = np.linalg.norm(state.deviation_vector - rigid.pose(q).deviation_vector)
                angles = ", ".join(f"{a:g}" for a in q_deg[1:])
                print(
                    f"| {name} | {angles} | {before * 1e3:.1f} | {state.deviation * 1e3:.1f} "
                    f"| {(state.deviation - before) * 1e3:+.1f} | {oil * 1e3:.1f} |"
                )
    return 0


if __name__ == "__main__":
    sys.exit(main())
