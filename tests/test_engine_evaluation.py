"""Engine.evaluation: the chain a solver's iterates read, before it becomes a BatchState."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

import boomkit

ROOT = Path(__file__).resolve().parents[1]


@pytest.mark.parametrize(
    ("urdf", "theory"),
    [
        ("boom_24m_3r.urdf", "linear"),
        ("boom_52m_5rz.urdf", "linear"),  # cylinders and compliant joints
        ("boom_24m_3r.urdf", "second-order"),
    ],
)
def test_evaluation_is_evaluate_before_its_batch_state(urdf, theory):
    """batch_state(evaluation()) is evaluate()'s state, bit for bit, on either backend.

    And deflected_endpoint gives that state's deflected endpoint frames and placements.
    """
    boom = boomkit.load(ROOT / "urdf" / urdf)
    rng = np.random.default_rng(20)
    lo, hi = np.maximum(boom.lower, -np.pi), np.minimum(boom.upper, np.pi)
    q = rng.uniform(lo, hi, (7, lo.size))
    bits = np.uint64
    for backend in ("vector", "pinocchio"):
        engine = boom.engine(backend=backend, theory=theory)
        for check in (True, False):
            ev = engine.evaluation(q, check_buckling=check)
            state = engine.evaluate(q, check_buckling=check, ratios=False)
            again = engine.batch_state(ev, ratios=False)
            p, r, o_mi = engine.deflected_endpoint(ev)
            for mine, theirs in (
                (p, state.endpoint_deflected),
                (r, state.rotation_deflected),
                (o_mi, state.oMi_deflected),
                (again.endpoint_deflected, state.endpoint_deflected),
                (again.endpoint_rigid, state.endpoint_rigid),
                (again.static_torque, state.static_torque),
            ):
                np.testing.assert_array_equal(mine.view(bits), theirs.view(bits))


@pytest.mark.parametrize("urdf", ["boom_24m_3r", "boom_52m_5rz", "boom_36m_4r"])
def test_a_compiled_evaluation_does_no_arithmetic_in_numpy(urdf):
    """Where Engine.compiled, overflowing loads raise nothing under numpy's strictest errors.

    Such an engine runs its small batches without numpy's error guard: it is to have
    nothing to guard. The heaviest loads taken (far beyond any boom) bend it beyond
    plausibility in the kernels alone, and the poses are refused as implausible, as ever.
    """
    import boomkit

    boom = boomkit.load(Path(__file__).parents[1] / "urdf" / f"{urdf}.urdf")
    rng = np.random.default_rng(16)
    q = rng.uniform(np.maximum(boom.lower, -1.0), np.minimum(boom.upper, 1.0), (5, len(boom.lower)))
    for load in (boomkit.Load(), boomkit.Load(density=1e7)):
        engine = boom.engine(load)
        assert engine.compiled
        with np.errstate(all="raise"):
            state = engine.evaluate(q, sensor_fractions=(0.5,))
            ev = engine.evaluation(q[:1])
            refused = engine.implausible(ev)
        assert state.implausible().all() == (load != boomkit.Load())
        assert refused.shape == (1,)
    assert not boom.engine(theory="second-order").compiled
