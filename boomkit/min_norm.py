"""Minimum-norm least-squares solutions of stacks of 3-row systems a x = b, and null spaces.

The Newton steps of :mod:`boomkit.compensation` solve, for every pose, a position task
of three rows in the joints (and then the orientation in the null space it leaves).
Singular values of a at or below a tolerance count as zero. Most poses are far from
singular, and for them the pseudo-inverse is aᵀ (a aᵀ)⁻¹, the Gram matrix's adjugate over
its determinant; the others take a one-sided Jacobi SVD of aᵀ, which resolves small
singular values to their own relative precision. Both are compiled
(``boomkit/_newton.c``), pose by pose, so a pose's digits never depend on its batch.
"""

from __future__ import annotations

from typing import Literal, overload

import numpy as np

from boomkit import _newton
from boomkit.kernels import checked

checked("_newton")  # built, and from this source

__all__ = ["CONDITION", "min_norm"]

#: The closed form where the Gram matrix's smallest eigenvalue is provably at least this
#: fraction of its trace (det / trace², a lower bound of it; condition number ≤ 1e8, the
#: singular values' ratio ≤ 1e4) and above twice the tolerance squared (no singular value
#: is dropped): there it loses no more digits than the SVD. Defined in the kernel.
CONDITION: float = _newton.CONDITION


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

    Args:
        a: the systems, (n, 3, nv), nv ≤ 64.
        b: their right-hand sides, (n, 3).
        tol: the singular values of each a that count as zero, at or below (n,).
        null_space: also the projectors onto the null spaces.

    Returns:
        x (n, nv); the projector onto the null space of each a (n, nv, nv), or ``None``
        with ``null_space=False`` (a caller that does not read it); and which poses were
        solved in closed form (full row rank, well-conditioned), (n,) bool.
    """
    n, _, nv = a.shape
    x = np.empty((n, nv))
    null = np.empty((n, nv, nv)) if null_space else None
    full = np.empty(n, dtype=bool)
    _newton.min_norm(
        np.ascontiguousarray(a, dtype=float),
        np.ascontiguousarray(b, dtype=float),
        np.ascontiguousarray(np.broadcast_to(tol, (n,)), dtype=float),
        x,
        null,
        full,
    )
    return x, null, full
