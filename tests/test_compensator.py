"""The control-loop compensators: the answers of compensate, reach and path, warm-started."""

from __future__ import annotations

import gc
import json
import tracemalloc
from pathlib import Path

import numpy as np
import pytest
from conftest import ROOT

import boomkit
from boomkit.errors import ArgumentError, BoomkitError, JointLimitError, PoseError

BOOMS = {
    name: ROOT / "urdf" / f"{name}.urdf" for name in ("boom_24m_3r", "boom_36m_4r", "boom_52m_5rz")
}
CONCRETE = boomkit.Load(line_mass=29.5)


@pytest.fixture(scope="module")
def booms() -> dict[str, boomkit.Boom]:
    return {name: boomkit.load(path) for name, path in BOOMS.items()}


def _random_poses(boom: boomkit.Boom, count: int, seed: int) -> np.ndarray:
    """Poses spread over the inner 80 % of the ranges (a slew of at most ±π)."""
    lo = np.maximum(boom.lower, -np.pi)
    hi = np.minimum(boom.upper, np.pi)
    rng = np.random.default_rng(seed)
    return lo + (0.1 + 0.8 * rng.random((count, lo.size))) * (hi - lo)


def _smooth_path(boom: boomkit.Boom, steps: int) -> np.ndarray:
    """A 1 kHz joint path: each joint a sine of up to about 10°/s about the middle pose."""
    mid = np.clip((boom.lower + boom.upper) / 2, -0.5, 0.5)
    t = np.arange(steps)[:, None] / 1000.0
    amplitude = np.radians(10.0) * np.ones(mid.size)
    period = np.linspace(6.0, 12.0, mid.size)
    return mid + amplitude * np.sin(2 * np.pi * t / period)


def _agree(boom, comp, q, theory="linear"):
    """The compensator's command at ``q`` against boomkit.compensate's, when both apply."""
    try:
        ref = boom.compensate(q, "exact", load=CONCRETE, theory=theory)
    except BoomkitError as err:
        with pytest.raises(type(err)):
            comp(q)
        return None
    step = comp(q)
    if step.converged and ref.unmet == () and ref.iterations < 30:
        np.testing.assert_allclose(step.q_command, ref.q_command, rtol=0, atol=1e-9)
        assert step.limited == ref.limited
    return step


@pytest.mark.parametrize("name", list(BOOMS))
@pytest.mark.parametrize("theory", ["linear", "second-order"])
def test_equals_compensate_on_random_poses(booms, name, theory):
    """Cold, or with warm=False, the command is compensate's; warm on the 24 m too (1e-9 rad)."""
    boom = booms[name]
    poses = _random_poses(boom, 8 if theory == "linear" else 4, seed=len(name))
    warm = boom.compensator(load=CONCRETE, theory=theory)
    every = boom.compensator(load=CONCRETE, theory=theory, warm=False)
    agreed = 0
    for q in poses:
        first = _agree(boom, boom.compensator(load=CONCRETE, theory=theory), q, theory)
        again = _agree(boom, every, q, theory)
        if first is not None:
            ref = boom.compensate(q, "exact", load=CONCRETE, theory=theory)
            # A cold start is compensate's own iteration: the same numbers.
            for step in (first, again):
                np.testing.assert_array_equal(step.q_command, ref.q_command)
                assert step.steps == ref.iterations
            agreed += 1
        if name == "boom_24m_3r":
            # A slew and three luffing joints: one answer, whatever the start.
            _agree(boom, warm, q, theory)
    assert agreed >= len(poses) // 2  # most random poses are ordinary ones


@pytest.mark.parametrize("name", ["boom_24m_3r", "boom_52m_5rz"])
def test_a_smooth_path_takes_at_most_two_steps_a_call(booms, name):
    """Along a 1 kHz path every call after the first converges in ≤ 2 Newton steps."""
    boom = booms[name]
    comp = boom.compensator(load=CONCRETE)
    path = _smooth_path(boom, 300)
    steps = []
    for q in path:
        step = comp(q)
        assert step.converged and step.residual < 1e-6
        steps.append(step.steps)
    assert max(steps[1:]) <= 2


@pytest.mark.parametrize("name", ["boom_24m_3r", "boom_52m_5rz"])
def test_the_warm_start_meets_the_tolerances_at_once_along_a_smooth_path(booms, name):
    """Extrapolated from refined corrections, nearly every warm call takes no Newton step.

    The start is the parabola through the last three corrections, each refined by one
    unevaluated step from its answer; without the refinement about half the calls of the
    24 m boom took a step (the answers' tolerance-sized errors carried on).
    """
    boom = booms[name]
    comp = boom.compensator(load=CONCRETE)
    steps = np.array([comp(q).steps for q in _smooth_path(boom, 400)])
    assert (steps[1:] == 0).mean() >= 0.95
    assert comp.last is not None and comp.last.converged


@pytest.mark.parametrize("name", ["boom_24m_3r", "boom_52m_5rz"])
def test_a_start_judged_met_is_exact_newtons_own_answer_bit_for_bit(booms, name, monkeypatch):
    """The cycle's own judgement of its start gives what Newton gives from it, every bit.

    A second compensator is made to find every start short (its shortcut's judge reports
    none done), so that exact_newton judges and answers it; both see the same path.
    """
    import boomkit.compensator as module

    boom = booms[name]
    path = _smooth_path(boom, 60)
    fast = boom.compensator(load=CONCRETE)
    want = [fast(q) for q in path]
    real = module._newton

    class ShortOfIt:
        def __getattr__(self, name):
            return getattr(real, name)

        @staticmethod
        def judge(*args):
            real.judge(*args)
            args[-1][:] = False  # done: never, so exact_newton is entered

    monkeypatch.setattr(module, "_newton", ShortOfIt())
    slow = boom.compensator(load=CONCRETE)
    for q, a in zip(path, want, strict=True):
        b = slow(q)
        for field in ("q_command", "target", "endpoint"):
            np.testing.assert_array_equal(getattr(b, field), getattr(a, field))
        assert (b.residual, b.steps, b.converged, b.limited) == (
            a.residual, a.steps, a.converged, a.limited,
        )  # fmt: skip
        assert b.orientation_residual == a.orientation_residual or (
            np.isnan(b.orientation_residual) and np.isnan(a.orientation_residual)
        )
    assert sum(a.steps == 0 for a in want[1:]) >= 50  # the shortcut was taken


def test_warm_steps_along_a_path_equal_compensate_on_the_24m_boom(boom):
    """Warm-started on a path, each command is compensate's to 1e-9 rad (the answer is unique)."""
    comp = boom.compensator(load=CONCRETE)
    path = _smooth_path(boom, 2001)
    for k, q in enumerate(path):
        step = comp(q)
        if k % 250 == 0:
            ref = boom.compensate(q, load=CONCRETE)
            assert step.converged and ref.iterations < 30
            np.testing.assert_allclose(step.q_command, ref.q_command, rtol=0, atol=1e-9)


@pytest.mark.parametrize("name", ["boom_36m_4r", "boom_52m_5rz"])
def test_free_joint_motions_are_pinned_not_drifting(booms, name):
    """With joints to spare, the warm command meets compensate's task and forgets its history.

    Reached along a path or after a reset from elsewhere, the command at a pose is the
    same (the free motions are pinned to q_desired, not carried from cycle to cycle),
    and meets the endpoint's position and orientation as compensate's does.
    """
    boom = booms[name]
    path = _smooth_path(boom, 1501)
    long_way, short_way = boom.compensator(load=CONCRETE), boom.compensator(load=CONCRETE)
    for q in path:
        step = long_way(q)
    for q in path[-20:]:
        near = short_way(q)
    ref = boom.compensate(path[-1], load=CONCRETE)
    for s in (step, near):
        assert s.converged and s.residual < 1e-6 and ref.residual < 1e-6
        assert s.orientation_residual < max(1e-8, 10 * ref.orientation_residual)
    np.testing.assert_allclose(step.q_command, near.q_command, rtol=0, atol=1e-9)


def test_the_clamp_flag_at_a_joint_limit(boom):
    """With j3 on its upper limit, the sag would luff it beyond: the step says it clamped."""
    q = np.radians([0, 30, -30, 40])
    ref = boom.compensate(q, load=CONCRETE)
    assert ref.limited == ("j3",)
    comp = boom.compensator(load=CONCRETE)
    for k in range(3):  # cold, then warm at the same and a nearby pose
        step = comp(q + np.radians([0, 0.01 * k, 0, 0]))
        assert step.clamped and step.limited == ("j3",)
        assert step.q_command[3] == boom.upper[3]
    np.testing.assert_allclose(comp.reset() or comp(q).q_command, ref.q_command, atol=1e-9)
    free = boom.compensator(load=CONCRETE)(np.radians([0, 30, -30, 10]))
    assert not free.clamped and free.limited == ()


def test_not_converged_when_out_of_steps(boom):
    """One Newton step from a cold start leaves millimetres: converged is False."""
    comp = boom.compensator(load=CONCRETE, max_steps=1)
    step = comp(np.radians([0, 5, -5, 35]))
    assert step.steps == 1 and not step.converged and step.residual > 1e-6
    full = boom.compensator(load=CONCRETE)(np.radians([0, 5, -5, 35]))
    assert full.converged and full.steps > 1 and full.residual < 1e-6


def test_reset_forgets_the_warm_start(boom):
    """After reset the call is a first call again: the same numbers as a new compensator's."""
    comp = boom.compensator(load=CONCRETE)
    comp(np.radians([0, 40, -60, 10]))
    assert comp.last is not None
    comp.reset()
    assert comp.last is None
    q = np.radians([10, 30, -40, 0])
    again, fresh = comp(q), boom.compensator(load=CONCRETE)(q)
    np.testing.assert_array_equal(again.q_command, fresh.q_command)
    assert again.steps == fresh.steps and comp.last is again


def test_paper_method_is_compensates(boom):
    """method="paper": the paper's one-shot correction, as compensate gives it."""
    comp = boom.compensator(load=CONCRETE, method="paper")
    for q in np.radians([[0, 5, -5, 35], [20, 40, -60, 10]]):
        step = comp(q)
        ref = boom.compensate(q, "paper", load=CONCRETE)
        np.testing.assert_array_equal(step.q_command, ref.q_command)
        assert step.steps == 1 and step.residual == pytest.approx(ref.residual, rel=1e-12)


def test_the_step_is_frozen_and_serialisable(boom):
    """A ControlStep cannot be changed, and to_dict gives its JSON form."""
    step = boom.compensator(load=CONCRETE)(np.radians([0, 40, -60, 10]))
    with pytest.raises(AttributeError):
        step.residual = 0.0  # type: ignore[misc]
    data = json.loads(json.dumps(step.to_dict()))
    assert data["converged"] is True and data["clamped"] is False
    assert data["residual"] == step.residual and len(data["q_command"]) == 4


def _boomkit_bytes(snapshot: tracemalloc.Snapshot) -> int:
    """Bytes allocated where boomkit's own code is the innermost frame (not numpy's caches)."""
    package = str(Path(boomkit.__file__).parent)
    return sum(
        s.size
        for s in snapshot.statistics("traceback")
        if s.traceback[0].filename.startswith(package)
    )


@pytest.mark.parametrize("which", ["compensator", "target"])
def test_nothing_grows_over_a_thousand_calls(boom, which):
    """What boomkit holds after 1000 more calls (500 of the slower target one) is the same."""
    more = 1000 if which == "compensator" else 500
    path = _smooth_path(boom, 200 + more)
    if which == "compensator":
        call = boom.compensator(load=CONCRETE)
        inputs = path
    else:
        call = boom.target_compensator(load=CONCRETE, q_from=path[0])
        inputs = boom.engine(CONCRETE).evaluate(path).endpoint_rigid
    for x in inputs[:20]:
        call(x)
    tracemalloc.start(1)
    try:
        for x in inputs[20:200]:
            call(x)
        gc.collect()
        before = _boomkit_bytes(tracemalloc.take_snapshot())
        for x in inputs[200:]:
            call(x)
        gc.collect()
        after = _boomkit_bytes(tracemalloc.take_snapshot())
    finally:
        tracemalloc.stop()
    # A kept step (a ControlStep and its arrays, hundreds of bytes) a call would be 0.1 MB.
    assert after - before < 2048, (before, after)


def test_bad_input_is_one_line(boom):
    """A wrong length, NaN, words or a value past a limit: one line naming what is wrong."""
    comp = boom.compensator()
    cases = [
        ([0.1, 0.2], PoseError, "expected 4 joint values"),
        ([0, np.nan, 0, 0], PoseError, "not a finite number"),
        ("fast", PoseError, "must be numbers"),
        ([0, 2.0, 0, 0], JointLimitError, "j1"),
    ]
    for q, kind, words in cases:
        with pytest.raises(kind, match=words) as err:
            comp(q)
        assert "\n" not in str(err.value)
    assert boom.compensator(allow_outside_limits=True)([0, 1.6, -0.5, 0.1]).q_command.shape == (4,)
    for kwargs, words in (
        ({"method": "none"}, "method"),
        ({"max_steps": 0}, "max_steps"),
        ({"theory": "third"}, "theory"),
        ({"load": 3}, "load"),
        ({"warm": "yes"}, "warm"),
    ):
        with pytest.raises(ArgumentError, match=words) as err:
            boom.compensator(**kwargs)
        assert "\n" not in str(err.value)
    with pytest.raises(boomkit.FrameNotFound):
        boom.compensator(frame="nowhere")
    tc = boom.target_compensator()
    for target, pitch, words in (
        ([1.0, 2.0], None, "three coordinates"),
        ([np.inf, 0, 5], None, "finite"),
        ([15.0, 2.0, 8.0], 2.0, "±90°"),
        ([[15.0, 2.0, 8.0], [15.0, 2.0, 8.0]], None, "one point"),
    ):
        with pytest.raises(PoseError if "one point" not in words else ArgumentError, match=words):
            tc(target, pitch)
    with pytest.raises(PoseError, match="weights"):
        boom.target_compensator(weights=[1, 2])


def test_target_compensator_is_reach_then_path(boom):
    """First call: Boom.reach's command; then each sample's: Boom.path's, to 1e-9 rad."""
    line = np.array([[15.0, -3.0, 8.0], [15.0, 3.0, 8.0], [11.0, 3.0, 4.0]])
    path = boom.path(line, step=0.1, load=CONCRETE)
    assert not path.stopped
    reach = boom.reach(line[0], load=CONCRETE)
    tc = boom.target_compensator(load=CONCRETE)
    first = tc(line[0])
    np.testing.assert_allclose(first.q_command, reach.q_command, rtol=0, atol=1e-12)
    assert first.converged and first.residual == pytest.approx(reach.residual, abs=1e-12)
    for k in range(1, path.q.shape[0]):
        step = tc(path.target[k])
        assert step.converged and step.residual < 1e-8
        np.testing.assert_allclose(step.q_command, path.q[k], rtol=0, atol=1e-9)
    tc.reset()
    assert tc.last is None
    np.testing.assert_allclose(tc(line[0]).q_command, reach.q_command, rtol=0, atol=1e-12)


def test_target_compensator_with_a_pitch_and_q_from(booms):
    """The 52 m boom with a pitch task and a reference pose: Boom.reach's answer, then warm."""
    boom = booms["boom_52m_5rz"]
    q_from = np.radians([0, 40, -50, 30, -30, -10])
    target = boom.engine(CONCRETE).evaluate(q_from[None]).endpoint_rigid[0]
    reach = boom.reach(target, pitch=-0.3, q_from=q_from, load=CONCRETE)
    tc = boom.target_compensator(load=CONCRETE, q_from=q_from)
    np.testing.assert_allclose(tc(target, -0.3).q_command, reach.q_command, rtol=0, atol=1e-12)
    step = tc(target + [0.0, 0.01, 0.0], -0.3)
    assert step.converged and step.residual < 1e-8 and step.steps <= 4


def test_an_unreachable_target_is_a_flag(boom):
    """Out of reach, the step says so and commands the nearest pose: no exception in a loop."""
    tc = boom.target_compensator()
    tc([15.0, 2.0, 8.0])
    step = tc([60.0, 0.0, 5.0])
    assert not step.converged and step.residual > 1.0


@pytest.mark.parametrize(
    ("name", "free"), [("boom_24m_3r", 0), ("boom_36m_4r", 1), ("boom_52m_5rz", 2)]
)
def test_free_directions_are_the_motions_the_task_leaves(booms, name, free):
    """A projector (P² = P) of rank luffing joints − 3, moving neither position nor orientation."""
    from boomkit.compensation import free_directions

    boom = booms[name]
    engine = boom.engine(CONCRETE, backend="pinocchio")
    jac = engine.jacobian(engine.evaluate(_random_poses(boom, 3, seed=7)))
    p = free_directions(jac)
    for k in range(3):
        assert np.trace(p[k]) == pytest.approx(free, abs=1e-9)
        np.testing.assert_allclose(p[k] @ p[k], p[k], atol=1e-12)
        np.testing.assert_allclose(p[k], p[k].T, atol=1e-12)
        np.testing.assert_allclose(jac[k] @ p[k], 0.0, atol=1e-12)


@pytest.mark.parametrize("name", ["boom_24m_3r", "boom_36m_4r", "boom_52m_5rz"])
def test_the_free_directions_kernel_is_the_null_spaces_composed(booms, name):
    """N L N from boomkit.min_norm's null spaces, to rounding (products in another order)."""
    from boomkit.compensation import ORIENTATION_FLOOR, POSITION_RCOND, free_directions
    from boomkit.min_norm import min_norm

    boom = booms[name]
    engine = boom.engine(CONCRETE)
    jac = engine.jacobian(engine.evaluate(_random_poses(boom, 20, seed=8)))
    jp, jo = jac[:, :3], jac[:, 3:]
    n = jac.shape[0]
    scale = np.maximum(np.abs(jp).max(axis=(1, 2), initial=0.0), 1.0)
    _, null, _ = min_norm(jp, np.zeros((n, 3)), POSITION_RCOND * scale)
    _, left, _ = min_norm(jo @ null, np.zeros((n, 3)), np.full(n, ORIENTATION_FLOOR))
    np.testing.assert_allclose(free_directions(jac), null @ left @ null, rtol=0, atol=1e-14)


def test_the_free_directions_kernel_refuses_a_jacobian_of_another_shape():
    """Not (n, 6, nv): a ValueError naming the array, no crash."""
    from boomkit import _newton

    with pytest.raises(ValueError, match="jac"):
        _newton.free_directions(np.zeros((2, 5, 4)), 1e-10, 1e-3, np.empty((2, 4, 4)))
    with pytest.raises(ValueError, match="out"):
        _newton.free_directions(np.zeros((2, 6, 4)), 1e-10, 1e-3, np.empty((2, 4, 3)))
