"""Benchmark: poses per second of boomkit's batched path, and against an FE frame model.

Run inside the venv (after ``scripts/test.sh`` has installed the test extras):

    .venv/bin/python scripts/bench.py [--random 10000] [--fe-poses 36] [--json FILE]

Single process. Targets on a 2-core machine: deflection ≥ 10,000 poses/s, exact
compensation ≥ 2,000 poses/s, and ≥ 200× the FE model's rate for the same answer.
"""

from __future__ import annotations

import argparse
import itertools
import json
import platform
import sys
import time
from pathlib import Path

import numpy as np
import pinocchio as pin

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "tests"))  # the FE model the tests use

from boomkit.batch import BatchKernel  # noqa: E402
from fe_model import ELEMENTS_PER_LINK, fe_endpoint_displacement  # noqa: E402

import boomkit  # noqa: E402
from boomkit.study import PAPER_GRID  # noqa: E402

TARGETS = {"deflection": 10_000, "exact compensation": 2_000}


def rate(func, poses: np.ndarray, repeat: int = 3) -> float:
    """Best poses per second of ``func(poses)`` over ``repeat`` runs."""
    best = np.inf
    for _ in range(repeat):
        start = time.perf_counter()
        func(poses)
        best = min(best, time.perf_counter() - start)
    return poses.shape[0] / best


def main() -> int:
    """Run the benchmark and print its table."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--random", type=int, default=10_000, help="random poses (default 10000)")
    parser.add_argument("--fe-poses", type=int, default=36, help="grid poses for the FE model")
    parser.add_argument("--json", help="also write the results as JSON")
    args = parser.parse_args()

    boom = boomkit.load(ROOT / "urdf" / "boom_24m_3r.urdf")
    kernel = BatchKernel(boom)
    grid = np.radians([(0, *g) for g in itertools.product(*PAPER_GRID.values())])
    rng = np.random.default_rng(0)
    random = rng.uniform(
        np.maximum(boom.lower, -np.pi), np.minimum(boom.upper, np.pi), (args.random, 4)
    )
    model = boom.model
    data = model.createData()
    fid = boom.boom_model.frame_id(boom.default_frame)

    def rigid(poses: np.ndarray) -> None:
        for q in poses:
            pin.framesForwardKinematics(model, data, q)
            pin.computeGeneralizedGravity(model, data, q)
            data.oMf[fid].translation.copy()

    cases = {
        "rigid statics (Pinocchio)": rigid,
        "deflection": kernel.evaluate,
        "paper compensation": lambda p: kernel.compensate(p, "paper"),
        "exact compensation": lambda p: kernel.compensate(p, "exact"),
    }
    results = {}
    for name, func in cases.items():
        results[name] = {
            "paper grid (216)": rate(func, grid),
            f"random ({args.random})": rate(func, random, repeat=1),
        }

    # The FE frame model on a spread of grid poses, and boomkit on the same poses.
    picks = grid[np.linspace(0, len(grid) - 1, args.fe_poses).astype(int)]
    start = time.perf_counter()
    fe = np.array([fe_endpoint_displacement(boom, tuple(np.degrees(q))) for q in picks])
    fe_rate = len(picks) / (time.perf_counter() - start)
    ours = kernel.evaluate(picks)
    ours_vec = ours.endpoint_deflected - ours.endpoint_rigid
    dev_diff = np.abs(np.linalg.norm(ours_vec, axis=1) - np.linalg.norm(fe, axis=1))
    vec_diff = np.linalg.norm(ours_vec - fe, axis=1)
    deflection_rate = results["deflection"]["paper grid (216)"]

    print(
        f"boomkit benchmark on {platform.processor() or platform.machine()}, "
        f"Python {platform.python_version()}, Pinocchio {pin.__version__}, single process"
    )
    print()
    print(
        f"{'case':<28} {'paper grid [poses/s]':>22} {f'random {args.random} [poses/s]':>26}  target"
    )
    for name, row in results.items():
        values = list(row.values())
        target = TARGETS.get(name)
        mark = (
            ""
            if target is None
            else f"≥ {target:,}: {'met' if min(values) >= target else 'NOT met'}"
        )
        print(f"{name:<28} {values[0]:>22,.0f} {values[1]:>26,.0f}  {mark}")
    print(
        f"{'FE frame model (PyNite)':<28} {fe_rate:>22,.1f} {'':>26}  "
        f"{ELEMENTS_PER_LINK} elements per link, {len(picks)} poses"
    )
    print()
    print(f"deflection speed-up over FE: {deflection_rate / fe_rate:,.0f}× (target ≥ 200×)")
    print(
        f"deviation |boomkit| − |FE| over those poses: max {dev_diff.max() * 1000:.3f} mm, "
        f"mean {dev_diff.mean() * 1000:.3f} mm; "
        f"vector difference max {vec_diff.max() * 1000:.3f} mm"
    )
    if args.json:
        Path(args.json).write_text(
            json.dumps(
                {
                    "rates": results,
                    "fe_rate": fe_rate,
                    "speedup": deflection_rate / fe_rate,
                    "deviation_difference_max_m": float(dev_diff.max()),
                    "vector_difference_max_m": float(vec_diff.max()),
                },
                indent=2,
            )
        )
    return 0


if __name__ == "__main__":
    sys.exit(main())
