"""What the benchmarks share: the best-of-N wall time, and the anchor of their ratios.

The anchor, one Pinocchio rigid-statics call, is measured as ``examples/control_loop.py``
measures it (:func:`rigid_statics_us`, re-exported here), so that every ratio any script
prints is to the same call.
"""

from __future__ import annotations

import sys
import time
from collections.abc import Callable
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "examples"))
from control_loop import rigid_statics_us  # noqa: E402

__all__ = ["best", "rigid_statics_us"]


def best(func: Callable[[], object], repeat: int) -> float:
    """Shortest wall time of ``func()`` over ``repeat`` runs [s]."""
    times = []
    for _ in range(repeat):
        start = time.perf_counter()
        func()
        times.append(time.perf_counter() - start)
    return min(times)
