"""The endpoint-target solver's compiled kernels (boomkit/_targets.c) against what they document.

The steps are held to the equations they solve (numpy.linalg.solve, lstsq and the
backward error of the Cholesky solve), the task and the errors to their formulas written
out in numpy in the kernel's order (bit for bit), the rigid frame to the engine's, and
one iteration of each phase to the solver's rules transcribed in numpy. One target and a
batch give the same bits; bad input raises TypeError or ValueError.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

import boomkit
from boomkit import _targets
from boomkit.targets import (
    _SETTINGS,
    AT_LIMIT,
    DAMPING_DOWN,
    DAMPING_MAX,
    DAMPING_MIN,
    DAMPING_UP,
    ETA2,
    MAX_STEP,
    PITCH_TOL,
    POSITION_TOL,
    STEP_TOL,
    _length,
    _up,
    default_weights,
    pitch_axis,
)


@pytest.fixture(scope="module")
def setup():
    """The 24 m boom's engine and the chains of 30 seeded poses."""
    boom = boomkit.load("urdf/boom_24m_3r.urdf")
    engine = boom.engine()
    rng = np.random.default_rng(7)
    lower, upper = boom.lower, boom.upper
    lo, hi = np.maximum(lower, -np.pi), np.minimum(upper, np.pi)
    q = rng.uniform(lo, hi, (30, engine.nv))
    ev = engine.evaluation(q)
    frames = ev.chain[3]
    jac = engine.chain_jacobian(frames[:, 0, :3, 3], ev.chain[1])
    return boom, engine, q, frames, jac


def _task_numpy(frames, jac, position, pitch, length, axis, up):
    """The task as the kernel documents it, in its order of sums."""
    p, rot = frames[:, 0, :3, 3], frames[:, 0, :3, :3]
    e = position - p
    a = jac[:, :3].copy()
    d = (rot[:, :, 0] * axis[0] + rot[:, :, 1] * axis[1]) + rot[:, :, 2] * axis[2]
    sin = np.clip((d[:, 0] * up[0] + d[:, 1] * up[1]) + d[:, 2] * up[2], -1.0, 1.0)
    now = np.array([math.asin(v) for v in sin])  # the C library's asin, as the kernel's
    if pitch is None:
        return e, a, now
    cos = np.maximum(np.sqrt(1.0 - sin * sin), 1e-9)
    x = np.stack(
        [
            (d[:, 1] * up[2] - d[:, 2] * up[1]) / cos,
            (d[:, 2] * up[0] - d[:, 0] * up[2]) / cos,
            (d[:, 0] * up[1] - d[:, 1] * up[0]) / cos,
        ],
        axis=1,
    )
    row = (x[:, 0, None] * jac[:, 3] + x[:, 1, None] * jac[:, 4]) + x[:, 2, None] * jac[:, 5]
    e = np.concatenate([e, (length * (pitch - now))[:, None]], axis=1)
    a = np.concatenate([a, (length * row)[:, None]], axis=1)
    return e, a, now


def _run_task(engine, frames, jac, rows, position, pitch, axis, kept=None):
    """The task kernel's e, a, endpoint and now; the chain it keeps written to ``kept``."""
    n, m = position.shape[0], 3 if pitch is None else 4
    e, a = np.full((n, m), np.nan), np.full((n, m, engine.nv), np.nan)
    endpoint, now = np.full((n, 3), np.nan), np.full(n, np.nan)
    if kept is None:
        kept = np.empty((n, 1, 4, 4)), np.empty((n, 6, engine.nv))
    length = _length(engine)
    _targets.task(frames, 0, jac, rows, position, pitch, length, axis, _up(engine), e, a,
                  endpoint, now, *kept)  # fmt: skip
    return e, a, endpoint, now


@pytest.mark.parametrize("with_pitch", [False, True])
def test_task_is_its_formula_bit_for_bit(setup, with_pitch):
    boom, engine, q, frames, jac = setup
    rng = np.random.default_rng(1)
    n = q.shape[0]
    position = rng.uniform(-10, 20, (n, 3))
    pitch = rng.uniform(-1, 1, n) if with_pitch else None
    axis, up, length = pitch_axis(engine), _up(engine), _length(engine)
    rows = np.arange(n, dtype=np.int64)
    kept = np.full((n, 1, 4, 4), np.nan), np.full((n, 6, engine.nv), np.nan)
    e, a, endpoint, now = _run_task(engine, frames, jac, rows, position, pitch, axis, kept)
    e_np, a_np, now_np = _task_numpy(frames, jac, position, pitch, length, axis, up)
    np.testing.assert_array_equal(e, e_np)
    np.testing.assert_array_equal(a, a_np)
    np.testing.assert_array_equal(now, now_np)
    np.testing.assert_array_equal(endpoint, frames[:, 0, :3, 3])
    # The chain kept at each target's row: the endpoint frame and Jacobian it was given.
    np.testing.assert_array_equal(kept[0], frames[:, :1])
    np.testing.assert_array_equal(kept[1], jac)
    # Without an axis no pitch is defined: NaN.
    _, _, _, none = _run_task(engine, frames, jac, rows, position, None, None)
    assert np.isnan(none).all()


def test_pitch_row_is_the_derivative_of_the_pitch(setup):
    """The pitch row: d(length · pitch)/dq of the rigid chain, by central differences."""
    boom, engine, q, _, _ = setup
    rigid = boom.engine()
    axis, length = pitch_axis(engine), _length(engine)
    joint = int(engine.frame_joints[engine.frame_id])
    placement = np.ascontiguousarray(engine.frame_placements[engine.frame_id])

    def chain(qs):
        _, oMi = rigid.kinematics.placements(qs)
        frames = np.empty((qs.shape[0], 1, 4, 4))
        _targets.frame(np.ascontiguousarray(oMi), joint, placement, frames)
        return frames, rigid.chain_jacobian(frames[:, 0, :3, 3], oMi)

    q0 = q[:5]
    frames, jac = chain(q0)
    rows = np.arange(5, dtype=np.int64)
    zero = np.zeros(5)
    _, a, _, now = _run_task(engine, frames, jac, rows, frames[:, 0, :3, 3].copy(), zero, axis)
    h = 1e-6
    for j in range(engine.nv):
        step = np.zeros(engine.nv)
        step[j] = h
        plus = _run_task(engine, *chain(q0 + step), rows, np.zeros((5, 3)), zero, axis)[3]
        minus = _run_task(engine, *chain(q0 - step), rows, np.zeros((5, 3)), zero, axis)[3]
        np.testing.assert_allclose(a[:, 3, j], length * (plus - minus) / (2 * h), atol=1e-6)
        # And the position rows are the frame Jacobian: d(endpoint)/dq.
        fp, fm = chain(q0 + step)[0], chain(q0 - step)[0]
        fd = (fp[:, 0, :3, 3] - fm[:, 0, :3, 3]) / (2 * h)
        np.testing.assert_allclose(a[:, :3, j], fd, atol=1e-6)
    assert np.isfinite(now).all()


def test_rigid_frame_is_the_engines(setup):
    boom, engine, q, _, _ = setup
    ev = engine.evaluation(q)
    _, oMi = engine.kinematics.placements(q)
    out = np.empty((q.shape[0], 1, 4, 4))
    joint = int(engine.frame_joints[engine.frame_id])
    _targets.frame(np.ascontiguousarray(oMi), joint, engine.frame_placements[engine.frame_id], out)
    np.testing.assert_array_equal(out, ev.chain[2])


def _systems(nv, n, m, seed):
    rng = np.random.default_rng(seed)
    a = rng.normal(size=(n, m, nv))
    e = rng.normal(size=(n, m))
    w = rng.uniform(0.05, 2.0, nv)
    return rng, a, e, w


def _lm_numpy(a, e, offset, w, held, damping):
    """The documented damped normal equations, held joints' rows and columns identity."""
    n, _, nv = a.shape
    out = np.empty((n, nv))
    for k in range(n):
        free = ~held[k]
        h = a[k].T @ a[k] + ETA2 * np.diag(w)
        h = h + damping[k] * np.diag(np.diag(h))
        g = a[k].T @ e[k] - ETA2 * w * offset[k]
        x = np.zeros(nv)
        x[free] = np.linalg.solve(h[np.ix_(free, free)], g[free])
        out[k] = x
    return out


@pytest.mark.parametrize("m", [3, 4])
def test_lm_step_solves_the_damped_normal_equations(m):
    nv, n = 5, 40
    rng, a, e, w = _systems(nv, n, m, 2)
    offset = rng.normal(size=(n, nv))
    damping = 10.0 ** rng.uniform(-12, 3, n)
    held = rng.random((n, nv)) < 0.25
    held[0] = False
    out = np.empty((n, nv))
    _targets.lm_step(a, e, offset, w, held, damping, ETA2, out)
    ref = _lm_numpy(a, e, offset, w, held, damping)
    assert (out[held] == 0.0).all()
    for k in range(n):
        free = ~held[k]
        h = a[k].T @ a[k] + ETA2 * np.diag(w)
        h = (h + damping[k] * np.diag(np.diag(h)))[np.ix_(free, free)]
        g = (a[k].T @ e[k] - ETA2 * w * offset[k])[free]
        # Cholesky is backward stable: the residual is rounding of h's and x's size …
        x = out[k, free]
        residual = np.abs(h @ x - g).max()
        assert residual <= 1e-13 * (np.abs(h).max() * np.abs(x).max() + np.abs(g).max())
        # … and the answer LU's to the system's condition.
        cond = np.linalg.cond(h)
        np.testing.assert_allclose(x, ref[k, free], rtol=0, atol=1e-14 * cond * np.abs(x).max())


@pytest.mark.parametrize("m", [3, 4])
def test_task_step_is_the_least_w_norm_solution(m):
    nv, n = 6, 40
    rng, a, e, w = _systems(nv, n, m, 3)
    held = rng.random((n, nv)) < 0.2
    held[0] = False
    out = np.empty((n, nv))
    _targets.task_step(a, e, w, held, out)
    assert (out[held] == 0.0).all()
    checked = 0
    for k in range(n):
        free = ~held[k]
        # The documented equations: dq = W^-1 A^T lam, (A W^-1 A^T + 1e-12 tr/m I) lam = e.
        aw = a[k] * np.where(free, 1.0 / w, 0.0)
        gram = aw @ a[k].T
        reg = gram + 1e-12 * (np.trace(gram) / m + 1e-300) * np.eye(m)
        want = aw.T @ np.linalg.solve(reg, e[k])
        cond = np.linalg.cond(reg)
        np.testing.assert_allclose(out[k], want, rtol=0, atol=1e-15 * cond * np.abs(want).max())
        # Where the task is well-conditioned (the regularisation then moves it by 1e-12
        # cond² at most), it is the least-W-norm solution (lstsq) and meets the task.
        s = 1.0 / np.sqrt(w[free])
        if free.sum() >= m and np.linalg.cond(a[k][:, free] * s) < 30:
            y = np.linalg.lstsq(a[k][:, free] * s, e[k], rcond=None)[0]
            np.testing.assert_allclose(out[k, free], s * y, rtol=1e-9, atol=1e-12)
            np.testing.assert_allclose(a[k] @ out[k], e[k], rtol=0, atol=1e-9)
            checked += 1
    assert checked > n // 4


def test_held_is_its_rule():
    rng = np.random.default_rng(4)
    lower, upper = np.array([-1.0, 0.0, -np.inf, 0.5]), np.array([1.0, 2.0, np.inf, 0.5])
    q = rng.choice([-1.0, 0.0, 1.0, 2.0, 0.5, 1e-13, 2 - 1e-13], size=(50, 4))
    dq = rng.choice([-1.0, 0.0, 1.0], size=(50, 4))
    out = np.empty((50, 4), dtype=bool)
    _targets.held(q, dq, lower, upper, AT_LIMIT, out)
    ref = ((q <= lower + AT_LIMIT) & (dq < 0)) | ((q >= upper - AT_LIMIT) & (dq > 0))
    np.testing.assert_array_equal(out, ref)


@pytest.mark.parametrize("m", [3, 4])
def test_errors_are_the_norms_and_tolerances(m):
    rng = np.random.default_rng(5)
    e = rng.normal(size=(60, m)) * 10.0 ** rng.integers(-12, 0, (60, 1))
    length = 24.0
    lower, upper = np.array([-1.0, 0.0, -2.0, 0.5]), np.array([1.0, 2.0, 0.0, 3.0])
    q = rng.uniform(lower - 0.1, upper + 0.1, (60, 4))
    q[:10] = lower  # on a limit, and just within AT_LIMIT of one and just beyond it
    q[10:20] = upper - AT_LIMIT
    q[20:30] = lower + 2 * AT_LIMIT
    position, pitch, met = np.empty(60), np.empty(60), np.empty(60, dtype=bool)
    at_limit = np.empty((60, 4), dtype=bool)
    _targets.errors(e, q, lower, upper, length, _SETTINGS, position, pitch, met, at_limit)
    np.testing.assert_array_equal(at_limit, (q <= lower + AT_LIMIT) | (q >= upper - AT_LIMIT))
    assert at_limit[:20].all() and not at_limit[20:30].any()
    ref_p = np.sqrt((e[:, 0] * e[:, 0] + e[:, 1] * e[:, 1]) + e[:, 2] * e[:, 2])
    np.testing.assert_array_equal(position, ref_p)
    np.testing.assert_array_equal(position, np.linalg.norm(e[:, :3], axis=1))
    ref_a = np.abs(e[:, 3]) / length if m == 4 else np.zeros(60)
    np.testing.assert_array_equal(pitch, ref_a)
    ref_met = (ref_p < POSITION_TOL) & ((ref_a < PITCH_TOL) if m == 4 else True)
    np.testing.assert_array_equal(met, ref_met)
    assert met.any() and not met.all()


def _lm_iteration_numpy(e, a, q, q_prev, q_ref, w, damping, merit, lower, upper):
    """One least-squares iteration as boomkit.targets documents it (before the kernel)."""
    offset = (q - q_ref) * np.sqrt(w)
    now = (e * e).sum(axis=1) + ETA2 * (offset * offset).sum(axis=1)
    worse = now > merit
    q, q_prev, damping, merit = q.copy(), q_prev.copy(), damping.copy(), merit.copy()
    q[worse] = q_prev[worse]
    damping[worse] *= DAMPING_UP
    good = ~worse
    damping[good] = np.maximum(damping[good] / DAMPING_DOWN, DAMPING_MIN)
    merit[good] = now[good]
    held = np.zeros_like(q, dtype=bool)
    dq = _lm_numpy(a[good], e[good], (q - q_ref)[good], w, held[good], damping[good])
    held_g = ((q[good] <= lower + AT_LIMIT) & (dq < 0)) | ((q[good] >= upper - AT_LIMIT) & (dq > 0))
    dq = _lm_numpy(a[good], e[good], (q - q_ref)[good], w, held_g, damping[good])
    dq *= np.minimum(1.0, MAX_STEP / np.maximum(np.abs(dq).max(axis=1), 1e-300))[:, None]
    stepped = np.clip(q[good] + dq, lower, upper)
    go = (np.abs(stepped - q[good]).max(axis=1) > STEP_TOL) & (damping[good] < DAMPING_MAX)
    rows = np.flatnonzero(good)
    q_prev[rows] = q[rows]
    q[rows[go]] = stepped[go]
    # Those that step and those undone to be retried, in the order of rows.
    stepping = np.zeros(q.shape[0], dtype=bool)
    stepping[rows[go]] = True
    following = np.flatnonzero(stepping | (worse & (damping < DAMPING_MAX)))
    final = np.zeros(q.shape[0], dtype=bool)
    final[rows[~go]] = True  # stopped where it was evaluated
    return q, q_prev, damping, merit, following, bool(held_g.any()), final


def _iteration_inputs(setup):
    boom, engine, q, frames, jac = setup
    n, nv = q.shape
    rng = np.random.default_rng(6)
    position = frames[:, 0, :3, 3] + rng.normal(scale=0.5, size=(n, 3))
    pitch = rng.uniform(-0.5, 0.5, n)
    lower, upper = np.ascontiguousarray(boom.lower), np.ascontiguousarray(boom.upper)
    q = np.clip(q, lower, upper)
    q[:4, 1] = lower[1]  # on a limit: held when the step points out
    q[4:8, 2] = upper[2]
    q_ref = np.clip(q + rng.normal(scale=0.2, size=q.shape), lower, upper)
    w = default_weights(lower, upper)
    damping = 10.0 ** rng.uniform(-12, 2, n)
    damping[8:10] = DAMPING_MAX / 2  # stationary after a worse step
    merit = np.full(n, np.inf)
    merit[8:14] = 0.0  # worse than the last
    return engine, position, pitch, q, q_ref, w, damping, merit, lower, upper, frames, jac


@pytest.mark.parametrize("with_pitch", [False, True])
def test_lm_iteration_is_the_documented_iteration(setup, with_pitch):
    engine, position, pitch, q, q_ref, w, damping, merit, lower, upper, frames, jac = (
        _iteration_inputs(setup)
    )
    pitch = pitch if with_pitch else None
    n, nv = q.shape
    length, axis, up = _length(engine), pitch_axis(engine), _up(engine)
    rows = np.arange(n, dtype=np.int64)
    e, a, _ = _task_numpy(frames, jac, position, pitch, length, axis, up)
    q_prev = np.clip(q + 0.01, lower, upper)
    ref = _lm_iteration_numpy(e / length, a / length, q, q_prev, q_ref, w, damping, merit,
                              lower, upper)  # fmt: skip
    got = [x.copy() for x in (q, q_prev, damping, merit)]
    iterations = np.zeros(n, dtype=np.int64)
    following = np.empty(n, dtype=np.int64)
    m = e.shape[1]
    task = [np.empty((n, m)), np.empty((n, m, nv)), np.empty((n, 3)), np.empty(n)]
    final = np.ones(n, dtype=bool)
    kept = np.full((n, 1, 4, 4), np.nan), np.full((n, 6, nv), np.nan)
    count = _targets.lm_iteration(
        frames, 0, jac, rows, position, pitch, length, axis, up, *got[:2], q_ref, w, *got[2:],
        iterations, lower, upper, _SETTINGS, following, *task, final, *kept,
    )  # fmt: skip
    # Every row's chain kept, undone or not: the one evaluated.
    np.testing.assert_array_equal(kept[0], frames[:, :1])
    np.testing.assert_array_equal(kept[1], jac)
    np.testing.assert_array_equal(following[:count], ref[4])
    np.testing.assert_array_equal(final, ref[6])
    # The task at the poses evaluated, as the task kernel writes it.
    np.testing.assert_array_equal(task[0], e)
    np.testing.assert_array_equal(task[1], a)
    np.testing.assert_array_equal(task[2], frames[:, 0, :3, 3])
    np.testing.assert_array_equal(
        task[3], _run_task(engine, frames, jac, rows, position, pitch, axis)[3]
    )
    np.testing.assert_array_equal(iterations, np.ones(n))
    np.testing.assert_array_equal(got[2], ref[2])  # the damping: the same rule, exactly
    np.testing.assert_allclose(got[3], ref[3], rtol=1e-13)  # merits: sums in their order
    np.testing.assert_array_equal(got[1], ref[1])
    np.testing.assert_allclose(got[0], ref[0], rtol=0, atol=1e-10)
    # Some rows of each kind: undone, stationary, stepped, stepping held on a limit.
    assert 0 < count < n and (ref[0] != q).any() and ref[5]


def test_polish_is_the_documented_step(setup):
    engine, position, pitch, q, _, w, _, _, lower, upper, frames, jac = _iteration_inputs(setup)
    n, nv = q.shape
    length, axis, up = _length(engine), pitch_axis(engine), _up(engine)
    e, a, _ = _task_numpy(frames, jac, position, pitch, length, axis, up)
    e[:3] = 1e-12  # met: dropped
    rows = np.arange(n, dtype=np.int64)[::-1].copy()
    got, iterations = q.copy(), np.zeros(n, dtype=np.int64)
    following = np.empty(n, dtype=np.int64)
    count = _targets.polish(e, a, rows, got, w, lower, upper, iterations, length, _SETTINGS,
                            math.inf, following)  # fmt: skip
    np.testing.assert_array_equal(following[:count], rows[rows >= 3])
    np.testing.assert_array_equal(iterations, (np.arange(n) >= 3).astype(int))
    np.testing.assert_array_equal(got[:3], q[:3])
    for k in range(3, n):
        free = np.ones(nv, dtype=bool)
        dq = np.empty((1, nv))
        _targets.task_step(a[k : k + 1], e[k : k + 1], w, ~free[None], dq)
        held = ((q[k] <= lower + AT_LIMIT) & (dq[0] < 0)) | (
            (q[k] >= upper - AT_LIMIT) & (dq[0] > 0)
        )
        _targets.task_step(a[k : k + 1], e[k : k + 1], w, held[None], dq)
        np.testing.assert_array_equal(got[k], np.clip(q[k] + dq[0], lower, upper))
    # Only the rows within near of their task: |e| < near, the norm numpy's (bit for bit).
    near = float(np.median(np.linalg.norm(e[3:], axis=1)))
    close, iterations = q.copy(), np.zeros(n, dtype=np.int64)
    count = _targets.polish(e, a, rows, close, w, lower, upper, iterations, length, _SETTINGS,
                            near, following)  # fmt: skip
    within = (np.linalg.norm(e, axis=1) < near) & (np.arange(n) >= 3)
    np.testing.assert_array_equal(following[:count], rows[within[rows]])
    np.testing.assert_array_equal(close[within], got[within])
    np.testing.assert_array_equal(close[~within], q[~within])
    assert 0 < count < n - 3


def test_one_target_is_the_batch_bit_for_bit(setup):
    engine, position, pitch, q, q_ref, w, damping, merit, lower, upper, frames, jac = (
        _iteration_inputs(setup)
    )
    n, nv = q.shape
    length, axis, up = _length(engine), pitch_axis(engine), _up(engine)

    def iterate(rows):
        state = [x.copy() for x in (q, q, damping, merit)]
        state += [np.zeros((n, 4)), np.zeros((n, 4, nv)), np.zeros((n, 3)), np.zeros(n)]
        state += [np.zeros(n, dtype=bool), np.zeros((n, 1, 4, 4)), np.zeros((n, 6, nv))]
        iterations, following = np.zeros(n, dtype=np.int64), np.empty(rows.size, dtype=np.int64)
        count = _targets.lm_iteration(
            np.ascontiguousarray(frames[rows]), 0, np.ascontiguousarray(jac[rows]), rows,
            position, pitch, length, axis, up, *state[:2], q_ref, w, *state[2:4], iterations,
            lower, upper, _SETTINGS, following, *state[4:],
        )  # fmt: skip
        return state, iterations, following[:count]

    batch, iterations, _ = iterate(np.arange(n, dtype=np.int64))
    e, a = np.empty((n, 4)), np.empty((n, 4, nv))
    endpoint, now = np.empty((n, 3)), np.empty(n)
    every = np.arange(n, dtype=np.int64)
    _targets.task(frames, 0, jac, every, position, pitch, length, axis, up, e, a, endpoint, now,
                  np.empty((n, 1, 4, 4)), np.empty((n, 6, nv)))  # fmt: skip
    polished = q.copy()
    _targets.polish(e, a, every, polished, w, lower, upper, np.zeros(n, dtype=np.int64),
                    length, _SETTINGS, math.inf, np.empty(n, dtype=np.int64))  # fmt: skip
    for k in range(n):
        one, _, _ = iterate(np.array([k], dtype=np.int64))
        for got, want in zip(one, batch, strict=True):
            np.testing.assert_array_equal(got[k], want[k])
        e1, a1 = np.empty((n, 4)), np.empty((n, 4, nv))
        rows = np.array([k], dtype=np.int64)
        _targets.task(frames[k : k + 1].copy(), 0, jac[k : k + 1].copy(), rows, position, pitch,
                      length, axis, up, e1, a1, np.empty((n, 3)), np.empty(n),
                      np.empty((n, 1, 4, 4)), np.empty((n, 6, nv)))  # fmt: skip
        np.testing.assert_array_equal(e1[k], e[k])
        np.testing.assert_array_equal(a1[k], a[k])
        alone = q.copy()
        _targets.polish(e, a, rows, alone, w, lower, upper, np.zeros(n, dtype=np.int64), length,
                        _SETTINGS, math.inf, np.empty(1, dtype=np.int64))  # fmt: skip
        np.testing.assert_array_equal(alone[k], polished[k])


def test_bad_input_raises_type_or_value_errors(setup):
    boom, engine, q, frames, jac = setup
    n, nv = q.shape
    lower, upper = np.ascontiguousarray(boom.lower), np.ascontiguousarray(boom.upper)
    w = default_weights(lower, upper)
    rows = np.arange(n, dtype=np.int64)
    position, axis, up = np.zeros((n, 3)), pitch_axis(engine), _up(engine)
    e, a = np.zeros((n, 3)), np.zeros((n, 3, nv))

    def task(**kw):
        args = dict(frames=frames, end=0, jac=jac, rows=rows, position=position, pitch=None,
                    length=24.0, axis=axis, up=up, e=e, a=a, endpoint=np.empty((n, 3)),
                    now=np.empty(n), frame=np.empty((n, 1, 4, 4)),
                    jac_out=np.empty((n, 6, nv)))  # fmt: skip
        args.update(kw)
        _targets.task(*args.values())

    with pytest.raises(TypeError):
        task(position=position.astype(np.float32))
    with pytest.raises(TypeError):
        task(jac=jac[:, :, ::-1])  # not C-contiguous
    with pytest.raises(ValueError):
        task(rows=np.array([n], dtype=np.int64))
    with pytest.raises(ValueError):
        task(jac=jac[:, :5].copy())
    with pytest.raises(ValueError):
        task(end=1)
    with pytest.raises(ValueError):
        task(pitch=np.zeros(n))  # a pitch needs four columns of e
    with pytest.raises(ValueError):
        task(pitch=np.zeros(n), axis=None, e=np.zeros((n, 4)), a=np.zeros((n, 4, nv)))
    with pytest.raises(ValueError):
        task(length=0.0)
    with pytest.raises(TypeError):
        task(rows=rows.astype(float))
    with pytest.raises(ValueError):
        task(frame=np.empty((n, 4, 3)))
    with pytest.raises(ValueError):
        task(jac_out=np.empty((n, 3, nv)))
    with pytest.raises(TypeError):
        task(jac_out=np.empty((n, 6, nv), dtype=np.float32))
    with pytest.raises(TypeError):
        _targets.task(frames)
    with pytest.raises(ValueError):
        _targets.lm_step(np.zeros((1, 3, 65)), np.zeros((1, 3)), np.zeros((1, 65)),
                         np.ones(65), np.zeros((1, 65), bool), np.zeros(1), ETA2,
                         np.empty((1, 65)))  # fmt: skip
    with pytest.raises(TypeError):
        _targets.lm_step(np.zeros((1, 3, 4)), np.zeros((1, 3)), np.zeros((1, 4)), np.ones(4),
                         np.zeros((1, 4)), np.zeros(1), ETA2, np.empty((1, 4)))  # fmt: skip
    with pytest.raises(ValueError):
        _targets.task_step(np.zeros((2, 5, 4)), np.zeros((2, 5)), np.ones(4),
                           np.zeros((2, 4), bool), np.empty((2, 4)))  # fmt: skip
    with pytest.raises(ValueError):
        _targets.held(np.zeros((2, 4)), np.zeros((2, 3)), np.zeros(4), np.ones(4), 0.0,
                      np.empty((2, 4), bool))  # fmt: skip
    with pytest.raises(ValueError):
        _targets.errors(np.zeros((2, 3)), np.zeros((2, 4)), lower, upper, 1.0, _SETTINGS[:3],
                        np.empty(2), np.empty(2), np.empty(2, bool),
                        np.empty((2, 4), bool))  # fmt: skip
    with pytest.raises(ValueError):
        _targets.errors(np.zeros((2, 3)), np.zeros((2, 4)), lower, upper, 1.0, _SETTINGS,
                        np.empty(2), np.empty(2), np.empty(2, bool),
                        np.empty((2, 3), bool))  # fmt: skip
    with pytest.raises(ValueError):
        _targets.frame(np.zeros((2, 3, 4, 4)), 3, np.eye(4), np.empty((2, 1, 4, 4)))
    common = dict(q=q.copy(), w=w, lower=lower, upper=upper)
    with pytest.raises(ValueError):
        _targets.polish(e, a, np.array([-1], dtype=np.int64), common["q"], w, lower, upper,
                        np.zeros(n, dtype=np.int64), 24.0, _SETTINGS, math.inf,
                        np.empty(1, dtype=np.int64))  # fmt: skip
    with pytest.raises(TypeError):
        _targets.polish(e, a, rows, common["q"], w, lower, upper, np.zeros(n), 24.0, _SETTINGS,
                        math.inf, np.empty(n, dtype=np.int64))  # fmt: skip
    with pytest.raises(TypeError):
        _targets.polish(e, a, rows, common["q"], w, lower, upper, np.zeros(n, dtype=np.int64),
                        24.0, _SETTINGS, "near", np.empty(n, dtype=np.int64))  # fmt: skip
    outputs = [np.empty((n, 3)), np.empty((n, 3, nv)), np.empty((n, 3)), np.empty(n)]
    kept = [np.empty((n, 1, 4, 4)), np.empty((n, 6, nv))]
    for following, final, chain in (
        (np.empty(n - 1, dtype=np.int64), np.empty(n, dtype=bool), kept),
        (np.empty(n, dtype=np.int64), np.empty(n - 1, dtype=bool), kept),
        (np.empty(n, dtype=np.int64), np.empty(n, dtype=bool), [kept[0], kept[1][:-1]]),
    ):
        with pytest.raises(ValueError):
            _targets.lm_iteration(
                frames, 0, jac, rows, position, None, 24.0, axis, up, q.copy(), q.copy(), q,
                w, np.zeros(n), np.zeros(n), np.zeros(n, dtype=np.int64), lower, upper,
                _SETTINGS, following, *outputs, final, *chain,
            )  # fmt: skip


def test_polish_stops_a_row_no_free_joint_can_move():
    """Every joint on its limit, the step pointing out: no finite step; the row stops."""
    lower, upper = np.zeros(3), np.ones(3)
    a = np.eye(3)[None].copy()
    e = np.full((1, 3), -1.0)  # towards every lower limit
    q, iterations = lower[None].copy(), np.zeros(1, dtype=np.int64)
    following = np.empty(1, dtype=np.int64)
    count = _targets.polish(e, a, np.zeros(1, dtype=np.int64), q, np.ones(3), lower, upper,
                            iterations, 24.0, _SETTINGS, math.inf, following)  # fmt: skip
    assert count == 0 and iterations[0] == 0
    np.testing.assert_array_equal(q, lower[None])


def test_pick_is_each_rows_chain_bit_for_bit(setup):
    """Each row's deflected chain where it is bent, else its rigid one: numpy's where."""
    boom, engine, q, _, _ = setup
    n = q.shape[0]
    ev = engine.evaluate(q, all_frames=True)
    frames_d, frames_r = ev.oMf_deflected, ev.oMf_rigid
    oD, oMi = np.ascontiguousarray(ev.oMi_deflected), np.ascontiguousarray(ev.oMi_rigid)
    bent = np.random.default_rng(3).random(n) < 0.5
    assert bent.any() and not bent.all()
    end = engine.frame_id
    frames, placements = np.full((n, 1, 4, 4), np.nan), np.full(oD.shape, np.nan)
    _targets.pick(bent, frames_d, frames_r, end, oD, oMi, frames, placements)
    mine = bent[:, None, None, None]
    np.testing.assert_array_equal(frames, np.where(mine, frames_d, frames_r)[:, end : end + 1])
    np.testing.assert_array_equal(placements, np.where(mine, oD, oMi))
    # Bad input: a mask of another length, an end beyond the frames, mismatched shapes.
    for args in (
        (bent[:-1], frames_d, frames_r, end, oD, oMi),
        (bent, frames_d, frames_r, frames_d.shape[1], oD, oMi),
        (bent, frames_d, frames_r[:-1], end, oD, oMi),
        (bent, frames_d, frames_r, end, oD, oMi[:, :-1].copy()),
    ):
        with pytest.raises(ValueError):
            _targets.pick(*args, frames, placements)
    with pytest.raises(TypeError):
        _targets.pick(bent.astype(float), frames_d, frames_r, end, oD, oMi, frames, placements)
    with pytest.raises(TypeError):
        _targets.pick(bent, frames_d, frames_r, end, oD, oMi, frames, placements[..., ::2])
