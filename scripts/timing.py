"""What the benchmarks share: the best-of-N wall time, the anchor of their ratios, stalls.

The anchor, one Pinocchio rigid-statics call, is measured as ``examples/control_loop.py``
measures it (:func:`rigid_statics_us`, re-exported here), so that every ratio any script
prints is to the same call. :func:`stalls` measures how often the machine stops a busy
Python loop, and for how long: what a control loop's p99 rides on.

Run alone (``python scripts/timing.py [seconds]``) it prints this machine's stalls.
"""

from __future__ import annotations

import sys
import time
from collections.abc import Callable
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "examples"))
from control_loop import rigid_statics_us  # noqa: E402

__all__ = ["best", "rigid_statics_us", "stalls"]


def best(func: Callable[[], object], repeat: int) -> float:
    """Shortest wall time of ``func()`` over ``repeat`` runs [s]."""
    times = []
    for _ in range(repeat):
        start = time.perf_counter()
        func()
        times.append(time.perf_counter() - start)
    return min(times)


def stalls(seconds: float = 2.0, longer_than_us: float = 20.0) -> dict[str, float]:
    """How often the machine stops a busy loop of this process, and for how long.

    The loop reads the clock as fast as it can for ``seconds``; a gap between two reads
    longer than ``longer_than_us`` is a stall (another process, the hypervisor, an
    interrupt). A call of T µs is caught by one with a chance of about T × the rate; where
    more than 1 % of calls are, a p99 latency is the call plus a stall.

    Returns:
        ``per_s``: stalls a second; ``median_us``, ``p90_us``: their durations [µs];
        ``busy_s``: the time looked at [s].
    """
    clock = time.perf_counter_ns
    limit = int(longer_than_us * 1000)
    gaps: list[int] = []
    start = last = clock()
    end = start + int(seconds * 1e9)
    while last < end:
        now = clock()
        if now - last > limit:
            gaps.append(now - last)
        last = now
    gaps.sort()
    busy = (last - start) / 1e9

    def at(fraction: float) -> float:
        return gaps[min(len(gaps) - 1, int(fraction * len(gaps)))] / 1000 if gaps else 0.0

    return {"per_s": len(gaps) / busy, "median_us": at(0.5), "p90_us": at(0.9), "busy_s": busy}


if __name__ == "__main__":
    found = stalls(float(sys.argv[1]) if len(sys.argv) > 1 else 2.0)
    print(
        f"{found['per_s']:.0f} stalls a second longer than 20 µs over {found['busy_s']:.1f} s "
        f"of a busy loop: median {found['median_us']:.0f} µs, p90 {found['p90_us']:.0f} µs"
    )
