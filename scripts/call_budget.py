"""The cost of calls alone: a first-order chain sketched straight on Pinocchio's bindings.

Not boomkit's physics (its products are random matrices) but the calls a per-pose path
written in Python on Pinocchio cannot avoid: forward kinematics and RNEA, each flexible
link's transmitted wrench and rotation read, one product per link, ``exp3``, the chain
composed; no checks and no results built. It prints their cost as a ratio to one
rigid-statics call (``forwardKinematics`` + ``rnea``), the anchor of issue 20's targets
(docs/background/performance.md). Run inside the venv: ``python scripts/call_budget.py``.
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pinocchio as pin

import boomkit

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "scripts"))
from timing import best, rigid_statics_us  # noqa: E402


def main() -> int:
    """Time the sketch on the 24 m boom and print its ratio to the anchor."""
    boom = boomkit.load(ROOT / "urdf" / "boom_24m_3r.urdf")
    model = boom.model
    data = model.createData()
    q = boom.mid_range_pose()
    v0 = np.zeros(model.nv)
    links = [link.joint_id for link in boom.flex_links]
    rng = np.random.default_rng(0)
    maps = [rng.normal(size=(9, 18)) for _ in links]
    g = model.gravity.linear
    last = model.njoints - 1

    def sketch(calls: int = 2000) -> None:
        for _ in range(calls):
            pin.forwardKinematics(model, data, q)
            pin.rnea(model, data, q, v0, v0)
            for k, j in enumerate(links):
                wrench = data.f[min(j + 1, last)].vector
                u = np.concatenate((wrench, data.oMi[j].rotation.T @ g))
                pin.exp3((u @ maps[k])[15:18])
            placement = np.eye(4)
            for j in range(1, model.njoints):
                placement = placement @ data.liMi[j].homogeneous

    sketch(200)
    anchor = rigid_statics_us(boom, q)
    cost = best(sketch, 5) / 2000 * 1e6
    print(f"the sketch: {cost:.1f} µs a pose, {cost / anchor:.1f}× one rigid-statics call "
          f"({anchor:.2f} µs)")  # fmt: skip
    return 0


if __name__ == "__main__":
    sys.exit(main())
