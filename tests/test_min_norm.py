"""The Newton steps' minimum-norm solves: the closed form equals the SVD's truncated solution."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from boomkit.compensation import MAX_STEP, ORIENTATION_FLOOR, POSITION_RCOND, prioritised_step
from boomkit.min_norm import _eigh, min_norm, well_conditioned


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
    x_eigh, null_eigh = _eigh(a, b, tol, True)
    assert null is not None and null_eigh is not None
    for i in range(a.shape[0]):
        x_ref, null_ref = svd_min_norm(a[i], b[i], tol[i])
        scale = np.abs(x_ref).max(initial=1.0)
        np.testing.assert_allclose(x[i], x_ref, rtol=0, atol=rtol * scale)
        np.testing.assert_allclose(null[i], null_ref, rtol=0, atol=rtol)
        # Where the closed form answered, the eigen-decomposition's answer is the same.
        np.testing.assert_allclose(x[i], x_eigh[i], rtol=0, atol=rtol * scale)
        np.testing.assert_allclose(null[i], null_eigh[i], rtol=0, atol=rtol)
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


def test_rank_deficient_and_ill_conditioned_poses_take_the_eigen_decomposition():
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
    # The last pose's a aᵀ has a condition of 1e9: the eigen-decomposition has its ulps × 1e9.
    full = check(a, b, np.array([tol] * 5 + [1e-6]), 1e-6)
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
    """Where well_conditioned holds, no singular value is dropped: the inverse is the pinv.

    Every singular value is above the tolerance and the smallest eigenvalue of a aᵀ at
    least 1e-8 of its trace.
    """
    rng = np.random.default_rng(seed)
    singular = np.sort(10.0 ** np.array(exponents))[::-1][None]
    a = stack(rng, singular, 4)
    tol = np.array([10.0**tol_exponent])
    gram = a @ a.transpose(0, 2, 1)
    inverse, good = well_conditioned(gram, tol)
    if good[0]:
        s = singular[0]
        assert s[-1] > tol[0] and s[-1] ** 2 >= 1e-8 * (s**2).sum() * (1 - 1e-6)
        np.testing.assert_allclose(inverse[0] @ gram[0], np.eye(3), atol=1e-7)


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
