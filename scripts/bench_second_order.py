"""Benchmark: second order against first order, measured in the same run (issue 20, item 3).

Run inside the venv:

    .venv/bin/python scripts/bench_second_order.py [--poses 1000 10000] [--repeat 3]

For the 24 m and 52 m booms: batch deflection, paper and exact compensation
(``Boom.study``) of random poses, and one ``Boom.pose`` at the mid-range pose, each as
the ratio of second order's best-of-N time to first order's. Also where second order's
time goes: its iterations per pose and the share of the buckling probe
(``check_buckling=False`` leaves it out).

Small matrix products of a batch cross OpenBLAS's threading threshold; on a machine
whose cores are busy its threads wait for each other and second order (the larger
products) slows far more than first order. ``OPENBLAS_NUM_THREADS=1`` takes that out.
"""

from __future__ import annotations

import argparse
import sys
from functools import partial
from pathlib import Path

import numpy as np

import boomkit

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "scripts"))
from timing import best, rigid_statics_us  # noqa: E402

SECOND = "second-order"


def anchor(boom: boomkit.Boom) -> float:
    """One rigid-statics call of the boom at its mid-range pose [s] (:mod:`timing`)."""
    return rigid_statics_us(boom, boom.mid_range_pose()) * 1e-6


def main() -> int:
    """Print the ratios of second order to first order."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--poses", type=int, nargs="+", default=[1000, 10000])
    parser.add_argument("--repeat", type=int, default=3)
    args = parser.parse_args()
    for name in ("boom_24m_3r", "boom_52m_5rz"):
        boom = boomkit.load(ROOT / "urdf" / f"{name}.urdf")
        rigid = anchor(boom)
        print(f"{name}: one rigid-statics call (the anchor) {rigid * 1e6:.2f} µs", flush=True)
        rng = np.random.default_rng(0)
        lo, hi = np.maximum(boom.lower, -np.pi), np.minimum(boom.upper, np.pi)
        for n in args.poses:
            poses = rng.uniform(lo, hi, (n, lo.size))
            for methods in ((), ("paper",), ("exact",)):
                first = best(partial(boom.study, poses, methods=methods), args.repeat)
                second = best(
                    partial(boom.study, poses, methods=methods, theory=SECOND), args.repeat
                )
                label = methods[0] if methods else "deflection"
                print(
                    f"{name} {n} poses, {label}: first {first / n * 1e6:.1f} µs/pose "
                    f"({first / n / rigid:.1f} anchors), second {second / n * 1e6:.1f} µs/pose "
                    f"({second / n / rigid:.1f} anchors): {second / first:.1f}×",
                    flush=True,
                )
            engine = boom.engine(theory=SECOND)
            engine.evaluate(poses[:10])
            full = best(partial(engine.evaluate, poses), args.repeat)
            bare = best(partial(engine.evaluate, poses, check_buckling=False), args.repeat)
            counts = np.bincount(engine.evaluate(poses).iterations)
            print(
                f"{name} {n} poses: iterations per pose {dict(enumerate(counts.tolist()))}, "
                f"the probe {(full - bare) / full:.0%} of second order's time",
                flush=True,
            )
        q = boom.mid_range_pose()
        boom.pose(q)
        boom.pose(q, theory=SECOND)
        first = best(partial(boom.pose, q), 200)
        second = best(partial(boom.pose, q, theory=SECOND), 100)
        print(
            f"{name} one Boom.pose: first {first * 1e6:.0f} µs ({first / rigid:.0f} anchors), "
            f"second {second * 1e6:.0f} µs ({second / rigid:.0f} anchors): "
            f"{second / first:.1f}× (target ≤ 3×)",
            flush=True,
        )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
