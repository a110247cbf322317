"""The Newton steps' compiled minimum-norm solves: both routes are the SVD's truncated solution."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from boomkit import _newton
from boomkit.compensation import (
    MAX_STEP,
    ORIENTATION_FLOOR,
    POSITION_RCOND,
    _bounded_step,
    prioritised_step,
)
from boomkit.min_norm import CONDITION, min_norm


def svd_min_norm(a: np.ndarray, b: np.ndarray, tol: float) -> tuple[np.ndarray, np.ndarray]:
    """The reference, one system: singular values ≤ tol dropped; x and the null projector."""
    u, s, vt = np.linalg.svd(a)
    k = int((s > tol).sum())
    x = vt[:k].T @ ((u[:, :k].T @ b) / s[:k])
    return x, np.eye(a.shape[1]) - vt[:k].T @ vt[:k]


def stack(rng: np.random.Generator, singular: np.ndarray, nv: int) -> np.ndarray:
    """Matrices (n, 3, nv) with the given singular values (n, 3), random singular vectors."""
    n = singular.shape[0]
    u = np.linalg.qr(rng.normal(size=(n, 3, 3)))[0]
    v = np.linalg.qr(rng.normal(size=(n, nv, nv)))[0][:, :, :3]
    return u @ (singular[:, :, None] * v.transpose(0, 2, 1))


def check(a: np.ndarray, b: np.ndarray, tol: np.ndarray, rtol: float) -> np.ndarray:
    """min_norm against the SVD reference pose by pose; returns which poses were closed-form."""
    x, null, full = min_norm(a, b, tol)
    x_only, none, full_too = min_norm(a, b, tol, False)
    assert none is None and np.array_equal(x_only, x) and np.array_equal(full_too, full)
    for i in range(a.shape[0]):
        x_ref, null_ref = svd_min_norm(a[i], b[i], tol[i])
        scale = np.abs(x_ref).max(initial=1.0)
        np.testing.assert_allclose(x[i], x_ref, rtol=0, atol=rtol * scale)
        np.testing.assert_allclose(null[i], null_ref, rtol=0, atol=rtol)
    return full


@pytest.mark.parametrize("nv", [3, 4, 6])
def test_well_conditioned_stacks_are_solved_in_closed_form_as_the_svd_solves_them(nv):
    """Singular values 0.1 to 30 (a boom's position Jacobian): all closed-form, as the SVD."""
    rng = np.random.default_rng(20)
    singular = np.sort(rng.uniform(0.1, 30.0, (200, 3)), axis=1)[:, ::-1]
    a = stack(rng, singular, nv)
    b = rng.normal(size=(200, 3))
    full = check(a, b, np.full(200, 1e-9), 1e-11)
    assert full.all()


def test_rank_deficient_and_ill_conditioned_poses_take_the_jacobi_svd():
    """Ranks 0–2, singular values at the tolerance, condition beyond 1e4: none closed-form."""
    rng = np.random.default_rng(21)
    tol = 1e-3
    singular = np.array(
        [
            [5.0, 2.0, 0.0],  # rank 2
            [5.0, 0.0, 0.0],  # rank 1
            [0.0, 0.0, 0.0],  # zero
            [5.0, 2.0, 0.9 * tol],  # below the tolerance: dropped
            [5.0, 2.0, 1.2 * tol],  # just above it: kept, but det/trace² cannot tell
            [30.0, 10.0, 9e-4],  # condition of a aᵀ beyond 1e8 (with a tolerance of 1e-6)
        ]
    )
    a = stack(rng, singular, 4)
    b = rng.normal(size=(6, 3))
    # The last pose's a aᵀ has a condition of 1e9; the Jacobi SVD of a resolves it as LAPACK's.
    full = check(a, b, np.array([tol] * 5 + [1e-6]), 1e-11)
    assert not full.any()


def test_a_mixed_stack_answers_each_pose_as_alone():
    """Poses of both routes in one stack: each pose's answer is its answer alone, bit for bit."""
    rng = np.random.default_rng(22)
    singular = np.sort(rng.uniform(0.1, 30.0, (40, 3)), axis=1)[:, ::-1]
    singular[::3, 2] = 0.0  # every third pose of rank 2
    a = stack(rng, singular, 4)
    b = rng.normal(size=(40, 3))
    tol = np.full(40, 1e-9)
    x, null, full = min_norm(a, b, tol)
    assert full.any() and not full.all()
    check(a, b, tol, 1e-10)
    for i in range(40):
        x_i, null_i, _ = min_norm(a[i : i + 1], b[i : i + 1], tol[i : i + 1])
        assert np.array_equal(x_i[0], x[i]) and np.array_equal(null_i[0], null[i])


@settings(max_examples=60, deadline=None)
@given(
    exponents=st.lists(st.floats(-8.0, 2.0), min_size=3, max_size=3),
    tol_exponent=st.floats(-10.0, 0.0),
    seed=st.integers(0, 2**32 - 1),
)
def test_the_closed_form_is_taken_only_where_no_singular_value_is_dropped(
    exponents, tol_exponent, seed
):
    """Where the closed form answers, every singular value is above the tolerance and kept.

    And the smallest eigenvalue of a aᵀ is at least CONDITION of its trace; either route's
    answer is the SVD's.
    """
    rng = np.random.default_rng(seed)
    singular = np.sort(10.0 ** np.array(exponents))[::-1][None]
    a = stack(rng, singular, 4)
    tol = np.array([10.0**tol_exponent])
    b = rng.normal(size=(1, 3))
    x, null, full = min_norm(a, b, tol)
    s = singular[0]
    if full[0]:
        assert s[-1] > tol[0] and s[-1] ** 2 >= CONDITION * (s**2).sum() * (1 - 1e-6)
    # Singular values within rounding of the tolerance may be taken either way; the SVD's
    # own error grows with the condition of what it keeps (compared where that is small).
    kept = s[s > tol[0]]
    rtol = 1e-12 * (kept.max() / kept.min()) ** 2 if kept.size else 1e-12
    if np.all(np.abs(s / tol[0] - 1.0) > 1e-6) and rtol <= 1e-6:
        x_ref, null_ref = svd_min_norm(a[0], b[0], tol[0])
        scale = np.abs(x_ref).max(initial=1.0)
        np.testing.assert_allclose(x[0], x_ref, rtol=0, atol=rtol * scale)
        np.testing.assert_allclose(null[0], null_ref, rtol=0, atol=rtol)


def reference_step(jp: np.ndarray, jo: np.ndarray, e_p: np.ndarray, e_o: np.ndarray) -> np.ndarray:
    """prioritised_step written with SVDs alone, one pose (jp (3, nv) …)."""
    scale = max(np.abs(jp).max(), 1.0)
    dq, null = svd_min_norm(jp, e_p, POSITION_RCOND * scale)
    z, _ = svd_min_norm(jo @ null, e_o - jo @ dq, ORIENTATION_FLOOR)
    step = dq + null @ z
    return step * min(1.0, MAX_STEP / max(np.abs(step).max(), 1e-300))


@pytest.mark.parametrize("nv", [4, 5, 6])
def test_prioritised_step_is_the_svd_solution(nv):
    """Newton steps as written with SVDs alone, and each pose's whatever its batch.

    Position first, orientation in its null space (of rank one with four joints), joints
    stopped at a limit (zero columns), a singular position.
    """
    rng = np.random.default_rng(23 + nv)
    n = 60
    jp = rng.normal(scale=10.0, size=(n, 3, nv))
    jo = rng.normal(size=(n, 3, nv))
    jo[n // 2 : 3 * n // 4] *= 1e-4  # the orientation barely moves: left out
    e_p = rng.normal(scale=1e-3, size=(n, 3))
    e_o = rng.normal(scale=1e-4, size=(n, 3))
    jp[::5, :, 1] = jo[::5, :, 1] = 0.0  # one joint stopped
    jp[::7, :, :2] = jo[::7, :, :2] = 0.0  # two stopped: the position of rank ≤ 2 (nv = 4)
    jp[3, 2] = jp[3, 1]  # a singular position
    step = prioritised_step(jp, jo, e_p, e_o)
    for i in range(n):
        np.testing.assert_allclose(
            step[i], reference_step(jp[i], jo[i], e_p[i], e_o[i]), rtol=0, atol=1e-12
        )
        # A pose's step is its own, bit for bit, whatever its batch.
        one = slice(i, i + 1)
        assert np.array_equal(prioritised_step(jp[one], jo[one], e_p[one], e_o[one])[0], step[i])


def reference_bounded(jac, e_p, e_o, q, free, limited, lower, upper):
    """The step within the joint ranges as documented, one pose, on :func:`reference_step`."""
    jp, jo = jac[:3], jac[3:]
    moved = np.zeros_like(q)
    dq = np.zeros_like(q)
    for _ in range(q.size):
        mask = free.astype(float)
        step = reference_step(jp * mask, jo * mask, e_p - jp @ moved, e_o - jo @ moved) * mask
        dq = step
        stepped = q + moved + step
        out = ((stepped < lower) | (stepped > upper)) & free
        if not out.any():
            break
        bound = np.where(stepped < lower, lower, upper)
        reach = np.where(out, (bound - q - moved) / np.where(step == 0.0, 1.0, step), np.inf)
        c = int(np.argmin(reach))
        moved[c] = bound[c] - q[c]
        free[c], limited[c] = False, True
    return np.clip(q + moved + dq, lower, upper)


@pytest.mark.parametrize("nv", [4, 6])
def test_bounded_step_stops_the_joint_that_meets_its_limit_first(nv):
    """Joints that the step would take past a limit stop there, the first first; the rest re-solve.

    Held to the rule written out with SVDs, pose by pose: the commands, which joints stop,
    and each pose's answer whatever its batch.
    """
    rng = np.random.default_rng(31 + nv)
    n = 80
    jac = rng.normal(scale=5.0, size=(n, 6, nv))
    e_p = rng.normal(scale=0.3, size=(n, 3))
    e_o = rng.normal(scale=0.05, size=(n, 3))
    lower, upper = np.full(nv, -0.5), np.full(nv, 0.5)
    q = rng.uniform(-0.5, 0.5, size=(n, nv))
    q[::4, 0] = 0.499  # a joint at its limit's edge
    free = rng.uniform(size=(n, nv)) > 0.1
    limited = ~free & (rng.uniform(size=(n, nv)) > 0.5)
    rows = np.arange(n)
    f, lim = free.copy(), limited.copy()
    got = _bounded_step(jac, e_p, e_o, q, rows, f, lim, lower, upper)
    stopped = 0
    for i in range(n):
        fi, li = free[i].copy(), limited[i].copy()
        want = reference_bounded(jac[i], e_p[i], e_o[i], q[i], fi, li, lower, upper)
        np.testing.assert_allclose(got[i], want, rtol=0, atol=1e-12)
        assert np.array_equal(f[i], fi) and np.array_equal(lim[i], li)
        stopped += int((fi != free[i]).sum())
        one = slice(i, i + 1)
        f1, l1 = free[one].copy(), limited[one].copy()
        alone = _bounded_step(
            jac[one], e_p[one], e_o[one], q[one], np.arange(1), f1, l1, lower, upper
        )
        assert np.array_equal(alone[0], got[i])
    assert stopped > n // 4  # the limits were met, often


def test_the_kernels_refuse_arrays_of_the_wrong_kind():
    """Wrong shapes, dtypes or read-only outputs: a TypeError or ValueError, never a crash."""
    a, b, tol = np.zeros((2, 3, 4)), np.zeros((2, 3)), np.ones(2)
    x, null, full = np.empty((2, 4)), np.empty((2, 4, 4)), np.empty(2, dtype=bool)
    with pytest.raises(ValueError, match="b: expected 6 items"):
        _newton.min_norm(a, np.zeros((2, 2)), tol, x, null, full)
    with pytest.raises(TypeError, match="float64"):
        _newton.min_norm(a.astype(np.float32), b, tol, x, null, full)
    with pytest.raises(TypeError, match="bool"):
        _newton.min_norm(a, b, tol, x, null, np.empty(2))
    with pytest.raises(ValueError, match="nv at most 64"):
        _newton.min_norm(np.zeros((1, 3, 65)), np.zeros((1, 3)), np.ones(1), x, None, full)
    frozen = np.empty((2, 4))
    frozen.flags.writeable = False
    with pytest.raises(TypeError, match="writable"):
        _newton.min_norm(a, b, tol, frozen, None, full)
    with pytest.raises(TypeError, match="12 arguments"):
        _newton.bounded_step(a)
    with pytest.raises(TypeError):
        _newton.prioritised_step(a, a, b, b, "x", 1.0, 1.0, x)


def test_judge_is_the_iterates_rule_written_out():
    """Errors, the nearest iterate remembered, done where within the tolerances or stuck."""
    from boomkit.compensation import ORIENTATION_TOL, POSITION_TOL
    from boomkit.kinematics import exp3, frame_errors

    rng = np.random.default_rng(41)
    n, nv = 30, 5
    rows = np.sort(rng.choice(n, 20, replace=False)).astype(np.int64)
    k = rows.size
    p_t = rng.normal(size=(k, 3))
    r_t = exp3(rng.normal(size=(k, 3)))
    p = p_t + rng.normal(size=(k, 3)) * 10.0 ** rng.uniform(-9, -5, (k, 1))
    r = exp3(rng.normal(size=(k, 3)) * 10.0 ** rng.uniform(-11, -7, (k, 1))) @ r_t
    q = rng.normal(size=(n, nv))
    free = rng.uniform(size=(n, nv)) > 0.2
    free[rows[:3]] = False  # nothing free: done whatever the error
    previous = np.full(n, np.inf)
    previous[rows[3:6]] = 0.0  # the orientation error barely moved (set below)
    best_err = rng.uniform(0.0, 2e-7, n)
    best_q, best_p, best_r = rng.normal(size=(n, nv)), np.zeros((n, 3)), np.zeros((n, 3, 3))
    want = [a.copy() for a in (previous, best_err, best_q, best_p, best_r)]
    e_p, err, e_o, norm_o = frame_errors(p_t, r_t, p, r)
    previous[rows[3:6]] = want[0][rows[3:6]] = norm_o[3:6] + 1e-13
    # The rule, as exact_newton wrote it in numpy.
    better = err < want[1][rows]
    where = rows[better]
    want[1][where], want[2][where] = err[better], q[where]
    want[3][where], want[4][where] = p[better], r[better]
    done_want = (err < POSITION_TOL) & (
        (norm_o < ORIENTATION_TOL) | (np.abs(want[0][rows] - norm_o) < 1e-12)
    )
    done_want |= ~free[rows].any(axis=1)
    want[0][rows] = norm_o
    out = np.empty((k, 3)), np.empty(k), np.empty((k, 3)), np.empty(k), np.empty(k, dtype=bool)
    _newton.judge(
        p_t, r_t, p, r, rows, q, free, previous, best_err, best_q, best_p, best_r,
        POSITION_TOL, ORIENTATION_TOL, *out,
    )  # fmt: skip
    for got, expected in zip(out[:4], (e_p, err, e_o, norm_o), strict=True):
        np.testing.assert_array_equal(got, expected)
    np.testing.assert_array_equal(out[4], done_want)
    assert done_want.any() and not done_want.all() and better.any() and not better.all()
    for got, expected in zip((previous, best_err, best_q, best_p, best_r), want, strict=True):
        np.testing.assert_array_equal(got, expected)
    with pytest.raises(ValueError, match="rows: out of range"):
        _newton.judge(
            p_t, r_t, p, r, rows + n, q, free, previous, best_err, best_q, best_p, best_r,
            POSITION_TOL, ORIENTATION_TOL, *out,
        )  # fmt: skip
