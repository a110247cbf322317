"""A 1 kHz control loop: the compensators' latency and memory, one call a cycle.

A smooth joint path sampled at 1 kHz is fed to ``boom.compensator()`` (desired joints
in, compensated command out), and the rigid endpoints of that path, as Cartesian
targets, to ``boom.target_compensator()``, on the 24 m and 52 m booms. The loop runs
each cycle as soon as the last is done (no sleeping: the figure wanted is the latency
of a call; ``run_loop(..., paced=True)`` sleeps to each 1 ms tick instead, as a
controller's loop does, and ``scripts/bench.py`` reports that too) and prints p50, p99
and the largest latency, in µs and as ratios to one
Pinocchio rigid-statics call (``forwardKinematics`` + ``rnea``) measured in the same
run, the Newton steps per call, and the memory: what N calls (1000) leave allocated, in
all and of boomkit's own (nothing of its should grow), and the most one call
allocates at once (tracemalloc).

Run from the repository's root: ``python examples/control_loop.py [--steps 10000]``.
"""

from __future__ import annotations

import argparse
import gc
import time
import tracemalloc
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
import pinocchio as pin

import boomkit

#: The loop's rate [Hz]: the path is sampled every 1/RATE s.
RATE = 1000.0
#: The booms of the table: URDF, the centre of the joint path and its amplitude [deg].
BOOMS = {
    "24 m": ("urdf/boom_24m_3r.urdf", [0, 40, -60, 10], [30, 15, 20, 10]),
    "52 m": ("urdf/boom_52m_5rz.urdf", [0, 40, -50, 30, -30, -10], [30, 10, 15, 15, 15, 10]),
}
CONCRETE = boomkit.Load(line_mass=29.5)  # a full DN125 pipeline [kg/m]


def joint_path(centre: list[float], amplitude: list[float], steps: int) -> np.ndarray:
    """A smooth joint path [rad], (steps, nv): each joint a sine about its centre.

    Periods of 10 s to 20 s (joint speeds of up to about 10°/s), one per joint, so that
    the joints do not move in step.
    """
    t = np.arange(steps)[:, None] / RATE
    period = np.linspace(10.0, 20.0, len(centre))
    return np.radians(centre + np.asarray(amplitude) * np.sin(2 * np.pi * t / period))


def rigid_statics_us(boom: boomkit.Boom, q: np.ndarray, calls: int = 2000) -> float:
    """One Pinocchio rigid-statics call (forwardKinematics + rnea) [µs], best of 7."""
    model = boom.model
    data = model.createData()
    v0 = np.zeros(model.nv)
    for _ in range(200):  # warm: the first calls fill the caches
        pin.forwardKinematics(model, data, q)
        pin.rnea(model, data, q, v0, v0)
    best = np.inf
    for _ in range(7):
        start = time.perf_counter()
        for _ in range(calls):
            pin.forwardKinematics(model, data, q)
            pin.rnea(model, data, q, v0, v0)
        best = min(best, time.perf_counter() - start)
    return best / calls * 1e6


def run_loop(call: Callable[[Any], Any], inputs: np.ndarray, paced: bool = False) -> dict[str, Any]:
    """Each input in turn through ``call``: latencies [µs], steps, convergence.

    The first call is the cold start (no previous answer) and is reported apart. With
    ``paced``, each call starts on its 1/RATE tick, the loop sleeping in between as a
    controller's would (the latency is still the call's alone).
    """
    n = inputs.shape[0]
    latency = np.empty(n)
    steps = np.empty(n, dtype=int)
    converged = np.empty(n, dtype=bool)
    clock = time.perf_counter_ns
    period = int(1e9 / RATE)
    tick = clock()
    for k in range(n):
        if paced:
            tick += period
            wait = tick - clock()
            if wait > 0:
                time.sleep(wait / 1e9)
        start = clock()
        step = call(inputs[k])
        latency[k] = (clock() - start) / 1000.0
        steps[k] = step.steps
        converged[k] = step.converged
    warm = latency[1:] if n > 1 else latency
    return {
        "first_us": float(latency[0]),
        "p50_us": float(np.percentile(warm, 50)),
        "p99_us": float(np.percentile(warm, 99)),
        "max_us": float(warm.max()),
        "overruns": int((warm > 1e6 / RATE).sum()),
        "mean_steps": float(steps[1:].mean()) if n > 1 else float(steps[0]),
        "max_steps": int(steps[1:].max()) if n > 1 else int(steps[0]),
        "converged": int(converged.sum()),
        "calls": n,
    }


def _owned(snapshot: tracemalloc.Snapshot) -> int:
    """Bytes allocated where boomkit's own code is the innermost frame (not numpy's caches)."""
    package = str(Path(boomkit.__file__).parent)
    return sum(
        s.size
        for s in snapshot.statistics("traceback")
        if s.traceback[0].filename.startswith(package)
    )


def memory(call: Callable[[Any], Any], inputs: np.ndarray) -> tuple[float, float, float]:
    """What ``len(inputs)`` calls leave allocated: per call, boomkit's own, and one call's peak.

    Measured under tracemalloc (which slows every call: not during the timing). The
    whole process's retained bytes include numpy's internal caches filling (a few kB
    over thousands of calls, bounded); boomkit's own are the bytes allocated by its code
    and still held (the last step and state it keeps, replaced each call).

    Returns:
        Bytes retained per call, boomkit's retained bytes after the calls less before
        them (0: nothing of its grows), and the most bytes one call held at once.
    """
    call(inputs[0])  # the caches a first call fills are not growth
    tracemalloc.start(1)
    try:
        for x in inputs[:10]:
            call(x)  # what is held from call to call is then held under tracemalloc
        gc.collect()
        before, owned = tracemalloc.get_traced_memory()[0], _owned(tracemalloc.take_snapshot())
        peak = 0
        for x in inputs:
            now = tracemalloc.get_traced_memory()[0]
            tracemalloc.reset_peak()
            call(x)
            peak = max(peak, tracemalloc.get_traced_memory()[1] - now)
        gc.collect()
        after = tracemalloc.get_traced_memory()[0]
        owned = _owned(tracemalloc.take_snapshot()) - owned
    finally:
        tracemalloc.stop()
    return (after - before) / len(inputs), float(owned), float(peak)


def measure(
    boom: boomkit.Boom,
    centre: list[float],
    amplitude: list[float],
    steps: int,
    which: str,
    memory_calls: int = 1000,
    load: boomkit.Load = CONCRETE,
    paced: bool = False,
) -> dict[str, Any]:
    """One row of the table: the compensator (``which="compensator"``) or the target one.

    ``paced``: the calls on the loop's ticks, sleeping between them (:func:`run_loop`).
    """
    path = joint_path(centre, amplitude, steps)
    if which == "compensator":
        make: Callable[[], Any] = lambda: boom.compensator(load=load)  # noqa: E731
        inputs = path
    else:
        make = lambda: boom.target_compensator(load=load, q_from=path[0])  # noqa: E731
        inputs = boom.engine(load).evaluate(path).endpoint_rigid
    row = run_loop(make(), inputs, paced)
    row["anchor_us"] = rigid_statics_us(boom, path[0])
    mem = make()
    row["retained_b"], row["owned_b"], row["peak_b"] = memory(
        mem, inputs[: min(memory_calls, steps)]
    )
    return row


def table(rows: dict[tuple[str, str], dict[str, Any]]) -> str:
    """The latency table, one line per boom and compensator."""
    head = (
        f"{'boom':<5} {'compensator':<12} {'p50 µs':>8} {'p99 µs':>8} {'max µs':>8} "
        f"{'p50 ×':>7} {'p99 ×':>7} {'max ×':>7} {'steps':>6} {'most':>5} "
        f"{'converged':>11} {'retained B/call':>16} {'boomkit B':>10} {'peak B/call':>12}"
    )
    lines = [head]
    for (name, which), r in rows.items():
        a = r["anchor_us"]
        lines.append(
            f"{name:<5} {which:<12} {r['p50_us']:>8.0f} {r['p99_us']:>8.0f} {r['max_us']:>8.0f} "
            f"{r['p50_us'] / a:>7.0f} {r['p99_us'] / a:>7.0f} {r['max_us'] / a:>7.0f} "
            f"{r['mean_steps']:>6.2f} {r['max_steps']:>5d} "
            f"{r['converged']:>5d}/{r['calls']:<5d} {r['retained_b']:>16.1f} "
            f"{r['owned_b']:>10,.0f} {r['peak_b']:>12,.0f}"
        )
    return "\n".join(lines)


def main() -> None:
    """Run the loops and print the table."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=10_000, help="cycles per loop (10000)")
    args = parser.parse_args()
    rows = {}
    for name, (urdf, centre, amplitude) in BOOMS.items():
        boom = boomkit.load(urdf)
        for which, label in (("compensator", "joints"), ("target", "target")):
            rows[(name, label)] = measure(boom, centre, amplitude, args.steps, which)
    anchors = ", ".join(f"{name} {rows[(name, 'joints')]['anchor_us']:.2f} µs" for name in BOOMS)
    print(
        f"{args.steps} cycles of a smooth path at {RATE:g} Hz, concrete-filled pipeline; "
        f"ratios (×) to one Pinocchio rigid-statics call (forwardKinematics + rnea): {anchors}"
    )
    print("joints: boom.compensator() (exact); target: boom.target_compensator()")
    print(
        "latency after the first (cold) call; steps: solver steps per call (mean, most); "
        f"memory over {min(1000, args.steps)} calls (boomkit B: boomkit's own bytes still "
        "held after them, less before)"
    )
    print(table(rows))
    first = ", ".join(f"{k[0]} {k[1]} {r['first_us'] / 1000:.1f} ms" for k, r in rows.items())
    print(f"first call (cold start): {first}")
    over = sum(r["overruns"] for r in rows.values())
    print(f"cycles over the 1 ms budget: {over} of {sum(r['calls'] - 1 for r in rows.values())}")


if __name__ == "__main__":
    main()
