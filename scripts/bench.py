"""Benchmark: boomkit's engine against its targets and against two FE frame models.

Run inside the venv (after ``scripts/test.sh`` has installed the test extras):

    .venv/bin/python scripts/bench.py [--random 10000] [--fe-poses 36] [--study-rows 1000000]
                                      [--loop-steps 10000] [--json FILE]

Single process, best of several runs (the machine's other load only ever slows a run
down). The targets and the figures measured before the engine was written once (the
manual's performance page, docs/background/performance.md) are printed beside each result.
"""

from __future__ import annotations

import argparse
import itertools
import json
import os
import platform
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
import pinocchio as pin

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "tests"))  # the FE models the tests use

sys.path.insert(0, str(ROOT / "examples"))  # the control loop's measurement
from control_loop import BOOMS as LOOP_BOOMS  # noqa: E402
from control_loop import measure as measure_loop  # noqa: E402
from fe_model import ELEMENTS_PER_LINK, fe_endpoint_displacement  # noqa: E402
from fe_opensees import opensees_endpoint_displacement  # noqa: E402
from timing import best, rigid_statics_us, stalls  # noqa: E402

import boomkit  # noqa: E402
from boomkit.compensation import compensate  # noqa: E402
from boomkit.study import PAPER_GRID  # noqa: E402

#: name: (target, unit, figure before the single engine); rates in poses/s, times in µs or s.
#: The earlier figures are commit e68fe5d measured on the same 2-core machine on 2026-12-14
#: (10,000 random poses; the study with 100,000 rows).
TARGETS = {
    "deflection": (150_000, "poses/s", 34_800),
    # Issue 19: the bundled 36 m boom, tapered (stations), boom 1 cylinder-driven and
    # the knuckles compliant, first order.
    "deflection, 36 m (stations, cylinder, compliance)": (100_000, "poses/s", None),
    "paper compensation": (80_000, "poses/s", 25_300),
    "exact compensation": (20_000, "poses/s", 6_060),
    "Boom.pose, one pose": (200, "µs", 856),
    "compensate exact, one pose": (1_000, "µs", 6_050),
    "boomkit pose, whole process": (0.4, "s", 1.03),
    "boomkit study --method none": (50_000, "rows/s", 10_700),
}


#: Issue 20's targets, as ratios to the anchor measured in the same run: one Pinocchio
#: rigid-statics call (forwardKinematics + rnea at zero velocity and acceleration) for
#: the per-pose figures, ``python -c "import numpy, pinocchio"`` for the whole process.
#: name: (largest ratio, what it is a ratio to).
RATIO_TARGETS: dict[str, tuple[float | None, str]] = {
    "Boom.pose, one pose": (25.0, "rigid statics call"),
    "compensate exact, one pose": (100.0, "rigid statics call"),
    "Boom.reach, one target": (2000.0, "rigid statics call"),
    "Boom.path, per sample": (200.0, "rigid statics call"),
    "second order, one pose": (3.0, "first-order Boom.pose"),
    "deflection, per pose in a batch": (3.5, "rigid statics call"),
    "exact compensation, per pose in a batch": (31.0, "rigid statics call"),
    "boomkit pose, whole process": (2.0, "python -c 'import numpy, pinocchio'"),
    # The 1 kHz loop of examples/control_loop.py (a smooth path, 10,000 cycles): p99 of
    # a call, as a ratio to one rigid-statics call of the same boom.
    "compensator, 1 kHz loop p99, 24 m": (150.0, "rigid statics call of the boom"),
    "compensator, 1 kHz loop p99, 52 m": (150.0, "rigid statics call of the boom"),
    # Issue 20 sets no target for the target compensator: its ratio is printed only.
    "target compensator, 1 kHz loop p99, 24 m": (None, "rigid statics call of the boom"),
    "target compensator, 1 kHz loop p99, 52 m": (None, "rigid statics call of the boom"),
}


def process_and_imports(
    command: list[str], imports: list[str], env: dict[str, str], runs: int = 7
) -> tuple[float, float]:
    """Shortest wall times of a command and of the imports alone [s], runs interleaved.

    Interleaved, so that the machine's load moves both alike; the first run of each
    fills the bytecode cache where there is one.
    """
    times: tuple[list[float], list[float]] = ([], [])
    for _ in range(runs + 1):
        for out, argv in zip(times, (command, imports), strict=True):
            start = time.perf_counter()
            subprocess.run(argv, check=True, capture_output=True, env=env)
            out.append(time.perf_counter() - start)
    return min(times[0][1:]), min(times[1][1:])


def verdict(name: str, value: float) -> str:
    """The target and the earlier figure for a result, and whether it is met."""
    target, unit, before = TARGETS[name]
    higher_is_better = unit.endswith("/s")
    met = value >= target if higher_is_better else value <= target
    sign = "≥" if higher_is_better else "≤"
    earlier = "" if before is None else f"; before: {before:,} {unit}"
    return f"target {sign} {target:,} {unit}: {'met' if met else 'NOT met'}{earlier}"


def main() -> int:
    """Run the benchmark and print its table."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--random", type=int, default=10_000, help="random poses (default 10000)")
    parser.add_argument("--fe-poses", type=int, default=36, help="grid poses for the FE models")
    parser.add_argument(
        "--study-rows", type=int, default=1_000_000, help="rows of the end-to-end study (1e6)"
    )
    parser.add_argument(
        "--loop-steps", type=int, default=10_000, help="cycles of the 1 kHz loops (10000)"
    )
    parser.add_argument("--json", help="also write the results as JSON")
    args = parser.parse_args()

    urdf = ROOT / "urdf" / "boom_24m_3r.urdf"
    boom = boomkit.load(urdf)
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

    # The batched API, Boom.study, evaluates in chunks of about a thousand poses.
    second = "second-order"
    cases = {
        "rigid statics (Pinocchio, per pose)": rigid,
        "deflection": lambda p: boom.study(p, methods=()),
        "paper compensation": lambda p: boom.study(p, methods=("paper",)),
        "exact compensation": lambda p: boom.study(p, methods=("exact",)),
        "second order: deflection": lambda p: boom.study(p, methods=(), theory=second),
        "second order: paper": lambda p: boom.study(p, methods=("paper",), theory=second),
        "second order: exact": lambda p: boom.study(p, methods=("exact",), theory=second),
    }
    results: dict[str, object] = {}
    rates = {}
    for name, func in cases.items():
        func(grid)  # warm the caches
        rates[name] = {
            "paper grid (216)": len(grid) / best(lambda f=func: f(grid), 20),
            f"random ({args.random})": args.random / best(lambda f=func: f(random), 5),
        }
    # The real boom of issue 19: tapered sections, a cylinder, compliant joints.
    boom36 = boomkit.load(ROOT / "urdf" / "boom_36m_4r.urdf")
    random36 = np.random.default_rng(1).uniform(
        np.maximum(boom36.lower, -np.pi), np.minimum(boom36.upper, np.pi), (args.random, 5)
    )
    boom36.study(random36[:1000], methods=())  # warm the caches
    name36 = "deflection, 36 m (stations, cylinder, compliance)"
    rate36 = args.random / best(lambda: boom36.study(random36, methods=()), 5)
    rates[name36] = {"paper grid (216)": float("nan"), f"random ({args.random})": rate36}
    results["rates"] = rates

    q1 = np.radians([0, 5, -5, 35])
    boom.pose(q1)
    compensate(boom, q1)
    single = {
        "Boom.pose, one pose": best(lambda: [boom.pose(q1) for _ in range(200)], 7) / 200 * 1e6,
        "compensate exact, one pose": best(lambda: [compensate(boom, q1) for _ in range(20)], 7)
        / 20
        * 1e6,
    }
    exe = Path(sys.executable).with_name("boomkit")
    command = [str(exe), "pose", str(urdf), "--q", "0", "5", "-5", "35"]
    imports = [sys.executable, "-c", "import numpy, pinocchio"]
    with tempfile.TemporaryDirectory() as cache:
        # As installed: boomkit's bytecode cached (as pip leaves it), not compiled at
        # every start as it is where PYTHONDONTWRITEBYTECODE is set; that figure too.
        installed = {k: v for k, v in os.environ.items() if k != "PYTHONDONTWRITEBYTECODE"}
        installed["PYTHONPYCACHEPREFIX"] = cache
        process, import_s = process_and_imports(command, imports, installed)
    compiling = {**os.environ, "PYTHONDONTWRITEBYTECODE": "1"}
    process_compiling, import_compiling = process_and_imports(command, imports, compiling)
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp) / "x.csv"
        study_cmd = [
            str(exe), "study", str(urdf), "--random", str(args.study_rows), "--method", "none",
            "-o", str(out),
        ]  # fmt: skip
        seconds = best(lambda: subprocess.run(study_cmd, check=True, capture_output=True), 2)
        rows = sum(1 for _ in out.open()) - 1
    # Endpoint targets: one reach (33 starts, rigid and bent), and a path per sample
    # (each warm-started from the last, the rigid IK beside it).
    target = np.array([15.0, 2.0, 8.0])
    boom.reach(target)
    line = np.array([[15.0, -3.0, 8.0], [15.0, 3.0, 8.0], [11.0, 3.0, 4.0]])
    samples = boom.path(line, step=0.1).q.shape[0]
    single["Boom.reach, one target"] = best(lambda: boom.reach(target), 5) * 1e6
    single["Boom.path, per sample"] = best(lambda: boom.path(line, step=0.1), 3) / samples * 1e6
    results["single"] = single
    # The anchors of the ratios (issue 20): one rigid-statics call, and the imports alone.
    anchor_us = rigid_statics_us(boom, q1)
    second_one = (
        best(lambda: [boom.pose(q1, theory="second-order") for _ in range(50)], 5) / 50 * 1e6
    )
    ratios = {
        name: single[name] / anchor_us
        for name in ("Boom.pose, one pose", "compensate exact, one pose")
    }
    ratios["Boom.reach, one target"] = single["Boom.reach, one target"] / anchor_us
    ratios["Boom.path, per sample"] = single["Boom.path, per sample"] / anchor_us
    ratios["second order, one pose"] = second_one / single["Boom.pose, one pose"]
    per_pose = {k: 1e6 / list(v.values())[1] for k, v in rates.items()}
    ratios["deflection, per pose in a batch"] = per_pose["deflection"] / anchor_us
    ratios["exact compensation, per pose in a batch"] = per_pose["exact compensation"] / anchor_us
    results["anchors"] = {"rigid statics call [µs]": anchor_us, "imports [s]": import_s}
    results["second order, one pose [µs]"] = second_one
    results["boomkit pose, whole process"] = process
    results["boomkit pose, whole process, compiling boomkit at every start"] = {
        "pose [s]": process_compiling, "imports [s]": import_compiling,
        "ratio": process_compiling / import_compiling,
    }  # fmt: skip
    ratios["boomkit pose, whole process"] = process / import_s
    # The compensators in a 1 kHz loop, measured as examples/control_loop.py measures
    # them (each call's latency, the first, cold one apart), each against one
    # rigid-statics call of its own boom measured beside it.
    loops = {}
    # What the loops' p99 rides on: how often this machine stops a busy loop, and how long.
    results["stalls"] = stalls(2.0)
    for size, (loop_urdf, centre, amplitude) in LOOP_BOOMS.items():
        loop_boom = boomkit.load(ROOT / loop_urdf)
        for which, label in (("compensator", "compensator"), ("target", "target compensator")):
            row = measure_loop(loop_boom, centre, amplitude, args.loop_steps, which, 200)
            loops[f"{label}, {size}"] = row
            ratios[f"{label}, 1 kHz loop p99, {size}"] = row["p99_us"] / row["anchor_us"]
        # Not judged: the same compensator with the loop sleeping to each 1 ms tick, as a
        # controller's does, which wakes it to caches others have used meanwhile.
        loops[f"compensator, {size}, paced (sleeping)"] = measure_loop(
            loop_boom, centre, amplitude, args.loop_steps, "compensator", 200, paced=True
        )
    results["control loops"] = loops
    results["ratios"] = ratios
    results["boomkit study --method none"] = rows / seconds

    # The FE frame models on a spread of grid poses, and boomkit on the same poses.
    picks = grid[np.linspace(0, len(grid) - 1, args.fe_poses).astype(int)]
    load = boomkit.Load(density=7000)
    start = time.perf_counter()
    fe = np.array([fe_endpoint_displacement(boom, tuple(np.degrees(q))) for q in picks])
    pynite_rate = len(picks) / (time.perf_counter() - start)
    start = time.perf_counter()
    fe_os = np.array([opensees_endpoint_displacement(boom, q, load) for q in picks])
    opensees_rate = len(picks) / (time.perf_counter() - start)
    ours = boomkit.load(urdf).engine(load).evaluate(picks)
    ours_vec = ours.deviation_vector
    dev_diff = np.abs(np.linalg.norm(ours_vec, axis=1) - np.linalg.norm(fe, axis=1))
    vec_diff = np.linalg.norm(ours_vec - fe, axis=1)
    peers = np.abs(fe_os - fe).max()
    deflection_rate = rates["deflection"][f"random ({args.random})"]

    print(
        f"boomkit benchmark on {platform.machine()} ({os.cpu_count()} cores), "
        f"Python {platform.python_version()}, Pinocchio {pin.__version__}, "
        f"numpy {np.__version__}, single process, best of several runs"
    )
    print()
    print(f"{'case':<38} {'paper grid':>12} {f'random {args.random}':>14}")
    for name, row in rates.items():
        values = list(row.values())
        mark = f"  {verdict(name, values[1])}" if name in TARGETS else ""
        if name == name36:
            anchor = list(rates["rigid statics (Pinocchio, per pose)"].values())[1]
            mark += f" ({values[1] / anchor:.2f}× the rigid statics rate)"
        if name.startswith("second order"):
            first = {"deflection": "deflection", "paper": "paper compensation"}.get(
                name.split(": ")[1], "exact compensation"
            )
            cost = list(rates[first].values())[1] / values[1]
            met = "met" if cost <= 3 else "NOT met"
            mark = f"  {cost:.1f}× the first-order cost (target ≤ 3×: {met})"
        print(f"{name:<38} {values[0]:>12,.0f} {values[1]:>14,.0f}  poses/s{mark}")
    print()
    for name, value in single.items():
        mark = verdict(name, value) if name in TARGETS else "(no target set)"
        print(f"{name:<38} {value:>12,.0f} µs   {mark}")
    print(
        f"{'boomkit pose, whole process':<38} {process:>12.2f} s    "
        f"{verdict('boomkit pose, whole process', process)} (bytecode cached, as installed; "
        f"compiling boomkit at every start, PYTHONDONTWRITEBYTECODE: {process_compiling:.2f} s, "
        f"{process_compiling / import_compiling:.2f}× the imports)"
    )
    print(
        f"{f'boomkit study --random {args.study_rows} --method none':<38} "
        f"{rows / seconds:>12,.0f} rows/s  {verdict('boomkit study --method none', rows / seconds)}"
    )
    print()
    print(
        f"As ratios (issue 20's targets) to one rigid-statics call, {anchor_us:.2f} µs in "
        f"this run, and to the imports of numpy and pinocchio, {import_s:.2f} s:"
    )
    for name, ratio in ratios.items():
        limit, anchor = RATIO_TARGETS[name]
        if limit is None:
            print(f"{name:<44} {ratio:>10,.1f}×  the {anchor} (no target in issue 20)")
            continue
        met = "met" if ratio <= limit else "NOT met"
        print(f"{name:<44} {ratio:>10,.1f}×  target ≤ {limit:,g}× the {anchor}: {met}")
    print()
    print(f"1 kHz loops, {args.loop_steps} cycles of a smooth path (examples/control_loop.py):")
    found = results["stalls"]
    print(
        f"  (this machine stopped a busy loop {found['per_s']:.0f} times a second for more than "
        f"20 µs: median {found['median_us']:.0f} µs, p90 {found['p90_us']:.0f} µs)"
    )
    for name, row in loops.items():
        print(
            f"{name:<36} p50 {row['p50_us']:>8,.0f} µs  p99 {row['p99_us']:>8,.0f} µs  "
            f"max {row['max_us']:>8,.0f} µs  ({row['p50_us'] / row['anchor_us']:,.0f}× / "
            f"{row['p99_us'] / row['anchor_us']:,.0f}× / {row['max_us'] / row['anchor_us']:,.0f}× "
            f"{row['anchor_us']:.2f} µs); {row['mean_steps']:.2f} steps a call, "
            f"{row['converged']}/{row['calls']} converged, "
            f"{row['retained_b']:.1f} B retained a call"
        )
    print()
    print(
        f"FE frame models, {ELEMENTS_PER_LINK} elements per link, {len(picks)} poses: "
        f"PyNite {pynite_rate:,.1f} poses/s, OpenSees {opensees_rate:,.1f} poses/s "
        f"(the two agree to {peers * 1e9:.2f} nm)"
    )
    print(
        f"deflection speed-up: {deflection_rate / pynite_rate:,.0f}× PyNite, "
        f"{deflection_rate / opensees_rate:,.0f}× OpenSees"
    )
    print(
        f"deviation |boomkit| − |FE| over those poses: max {dev_diff.max() * 1000:.3f} mm, "
        f"mean {dev_diff.mean() * 1000:.3f} mm; vector difference max "
        f"{vec_diff.max() * 1000:.3f} mm"
    )
    if args.json:
        results.update(
            pynite_rate=pynite_rate,
            opensees_rate=opensees_rate,
            deviation_difference_max_m=float(dev_diff.max()),
            vector_difference_max_m=float(vec_diff.max()),
        )
        Path(args.json).write_text(json.dumps(results, indent=2))
    return 0


if __name__ == "__main__":
    sys.exit(main())
