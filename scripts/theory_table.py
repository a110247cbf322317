"""Both theories against the corotational OpenSees frame: the manual's model table.

Run inside the venv: ``.venv/bin/python scripts/theory_table.py``. Prints one markdown
row per case: boomkit's deviation in linear and second-order theory, the FE's, and the
length of each theory's deviation-vector difference from the FE.
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "tests"))

from fe_opensees import opensees_endpoint_displacement  # noqa: E402
from test_second_order import CASES, ELEMENTS  # noqa: E402

import boomkit  # noqa: E402


def main() -> int:
    """Print the table."""
    print(
        "| boom | θ1, θ2, … [°] | load | FE [mm] | linear [mm] | miss | second order [mm] "
        "| miss | iterations |"
    )
    print("|---|---|---|---|---|---|---|---|---|")
    for name, q_deg, load in CASES:
        boom = boomkit.load(ROOT / "urdf" / f"{name}.urdf")
        q = np.radians(q_deg)
        fe = opensees_endpoint_displacement(boom, q, load, ELEMENTS, corotational=True)
        linear = boom.pose(q, load=load)
        second = boom.pose(q, load=load, theory="second-order")
        size = np.linalg.norm(fe)
        cells = []
        for state in (linear, second):
            miss = np.linalg.norm(state.deviation_vector - fe)
            cells += [
                f"{state.deviation * 1e3:.2f}",
                f"{miss * 1e3:.3f} mm, {100 * miss / size:.2f} %",
            ]
        angles = ", ".join(f"{a:g}" for a in q_deg[1:])
        print(
            f"| {name} | {angles} | {load.describe()} | {size * 1e3:.2f} | "
            + " | ".join(cells)
            + f" | {second.iterations} |"
        )
    return 0


if __name__ == "__main__":
    sys.exit(main())
