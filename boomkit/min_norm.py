"""Minimum-norm least-squares solutions of stacks of 3-row systems a x = b, and null spaces.

The Newton steps of :mod:`boomkit.compensation` solve, for every pose, a position task
of three rows in the joints (and then the orientation in the null space it leaves).
Singular values of a at or below a tolerance count as zero. The general route is an
eigen-decomposition of the 3 × 3 Gram matrix a aᵀ (its eigenvalues are the squared
singular values), with an SVD where that cannot resolve the tolerance. Most poses are
far from singular, and for them the pseudo-inverse is the inverse of the Gram matrix:
its adjugate over its determinant, a handful of products across the whole stack instead
of one LAPACK call a pose. Those poses take it; only the others the eigen-decomposition.
"""

from __future__ import annotations

from typing import Literal, overload

import numpy as np

__all__ = ["min_norm", "well_conditioned"]

#: The inverse of the Gram matrix where its smallest eigenvalue is at least this fraction
#: of its trace (condition number ≤ 1e8, the singular values' ratio ≤ 1e4): there the
#: closed form loses no more than the eigen-decomposition does.
_CONDITION = 1e-8

# The cofactor C_ij = g[i+1, j+1] g[i+2, j+2] − g[i+1, j+2] g[i+2, j+1] (indices mod 3)
# of each entry, as indices into the flattened 3 × 3 matrix (the signs are in the cycle).
_I = np.arange(3)
_P, _Q = (_I[:, None] + 1) % 3, (_I[:, None] + 2) % 3
_R, _S = (_I[None, :] + 1) % 3, (_I[None, :] + 2) % 3
# The four factors' indices in one array: one gather of them all, (4, 9).
_FACTORS = np.stack([(3 * _P + _R).ravel(), (3 * _Q + _S).ravel(),
                     (3 * _P + _S).ravel(), (3 * _Q + _R).ravel()])  # fmt: skip


def well_conditioned(gram: np.ndarray, tol: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The inverses of symmetric 3 × 3 Gram matrices, and where they are the pseudo-inverse.

    A Gram matrix (n, 3, 3) is taken as well-conditioned when det / trace² — a lower
    bound of its smallest eigenvalue (det = λ₁λ₂λ₃ and λ₂λ₃ ≤ trace²) — is above twice
    ``tol``² (every singular value above ``tol``: the pseudo-inverse truncates none) and
    above :data:`_CONDITION` × trace (the determinant then has its digits, and the
    inverse those of an eigen-decomposition). NaN or zero fails the test.

    Args:
        gram: a aᵀ, (n, 3, 3).
        tol: the singular values of a that count as zero, at or below (n,).

    Returns:
        The inverses (n, 3, 3) (meaningless where not well-conditioned) and where they
        hold, (n,) bool.
    """
    n = gram.shape[0]
    g = gram.reshape(n, 9)
    f = g[:, _FACTORS]
    adj = (f[:, 0] * f[:, 1] - f[:, 2] * f[:, 3]).reshape(n, 3, 3)
    # Sums of three written out: einsum's order of summation depends on the batch's size,
    # and a pose's digits must not.
    det = g[:, 0] * adj[:, 0, 0] + g[:, 1] * adj[:, 0, 1] + g[:, 2] * adj[:, 0, 2]
    trace = g[:, 0] + g[:, 4] + g[:, 8]
    good = det > trace * trace * np.maximum(2.0 * tol * tol, _CONDITION * trace)
    return adj / np.where(good, det, 1.0)[:, None, None], good


@overload
def min_norm(
    a: np.ndarray, b: np.ndarray, tol: np.ndarray, null_space: Literal[True] = ...
) -> tuple[np.ndarray, np.ndarray, np.ndarray]: ...


@overload
def min_norm(
    a: np.ndarray, b: np.ndarray, tol: np.ndarray, null_space: Literal[False]
) -> tuple[np.ndarray, None, np.ndarray]: ...


def min_norm(
    a: np.ndarray, b: np.ndarray, tol: np.ndarray, null_space: bool = True
) -> tuple[np.ndarray, np.ndarray | None, np.ndarray]:
    """Minimum-norm least-squares solutions of a x = b for stacks, and each null space.

    Singular values of a (n, 3, nv) at or below ``tol`` (n,) count as zero. Where the
    Gram matrix a aᵀ is well-conditioned (:func:`well_conditioned`) the pseudo-inverse is
    aᵀ (a aᵀ)⁻¹; elsewhere through an eigen-decomposition of a aᵀ (:func:`_eigh`).

    Returns:
        x (n, nv); the projector onto the null space of each a (n, nv, nv), or ``None``
        with ``null_space=False`` (a caller that does not read it); and which poses had
        full row rank, well-conditioned (n,) bool.
    """
    nv = a.shape[2]
    a_t = a.transpose(0, 2, 1)
    inverse, good = well_conditioned(a @ a_t, tol)
    if not good.any():
        x, null = _eigh(a, b, tol, null_space)
        return x, null, good
    # The closed form of every pose, the others' answers then replaced: each pose's digits
    # are those of the same products whatever its batch (numpy's matmul picks its kernel
    # by the operands' memory layout, which a selection of poses would change).
    pinv = a_t @ inverse
    x = (pinv @ b[..., None])[..., 0]
    null = np.eye(nv) - pinv @ a if null_space else None
    if not good.all():
        bad = np.flatnonzero(~good)
        x[bad], sub = _eigh(a[bad], b[bad], tol[bad], null_space)
        if null is not None:
            null[bad] = sub
    return x, null, good


def _eigh(
    a: np.ndarray, b: np.ndarray, tol: np.ndarray, null_space: bool
) -> tuple[np.ndarray, np.ndarray | None]:
    """:func:`min_norm` through an eigen-decomposition of a aᵀ, for any rank.

    Its eigenvalues are the squared singular values of a. Where a aᵀ is too
    ill-conditioned for that to resolve ``tol``, those poses alone take an SVD of a.
    """
    nv = a.shape[2]
    a_t = a.transpose(0, 2, 1)
    w, u = np.linalg.eigh(a @ a_t)
    top = w[:, -1:]
    floor = tol[:, None] ** 2
    # eigh resolves eigenvalues to about 1e-15 of the largest: below that, use an SVD.
    unsure = ((w > 0) & (w < 1e-12 * top) & (w > 0.01 * floor)).any(axis=1)
    keep = w > floor
    inv = np.where(keep, 1.0 / np.where(keep, w, 1.0), 0.0)
    # Pseudo-inverse aᵀ (a aᵀ)⁺ = aᵀ U diag(1/w) Uᵀ.
    pinv = a_t @ (u * inv[:, None, :]) @ u.transpose(0, 2, 1)
    x = np.einsum("nij,nj->ni", pinv, b)
    null = np.eye(nv) - pinv @ a if null_space else None
    if unsure.any():
        sub = np.flatnonzero(unsure)
        us, sv, vt = np.linalg.svd(a[sub], full_matrices=True)
        k = sv.shape[1]
        good = sv > tol[sub, None]
        coef = np.where(
            good, np.einsum("nij,ni->nj", us[..., :k], b[sub]) / np.where(good, sv, 1.0), 0.0
        )
        x[sub] = np.einsum("nk,nkj->nj", coef, vt[:, :k])
        rows = vt[:, :k] * good[..., None]
        if null is not None:
            null[sub] = np.eye(nv) - np.einsum("nki,nkj->nij", rows, rows)
    return x, null
