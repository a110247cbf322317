"""Rigid-body kinematics and statics of a Pinocchio model, for one pose or many.

Two backends answer the same questions — each joint's placement relative to its parent
(``liMi``) and to the base (``oMi``), the joint torques that hold the boom still, and the
wrench every joint transmits to its subtree — for an (n, nv) array of joint values:

* :class:`PinocchioKinematics` calls Pinocchio pose by pose (forward kinematics and
  RNEA at zero velocity and acceleration). It is the reference the tests hold the other
  to.
* :class:`VectorKinematics` reads the *same* ``pin.Model`` once — joint placements,
  parents, motion subspaces, inertias, gravity — and evaluates it in compiled kernels
  (``boomkit/_kernels.c``), the poses looped in C: what the engine runs, for one pose
  and a million alike. Revolute, continuous and prismatic joints on chains and trees.

The tests check that both agree to 1e-10 on every bundled boom and the example-robot-data
robots. Neither keeps state between calls except Pinocchio's scratch ``Data``, one per
thread, so a backend may be shared by threads.
"""

from __future__ import annotations

import threading
from typing import Protocol

import numpy as np
import pinocchio as pin

from boomkit import _kernels
from boomkit.errors import BoomkitError, PoseError
from boomkit.kernels import checked

checked("_kernels")

#: What a pose with a joint value that is not a finite number is refused with.
NOT_FINITE = (
    "joint values must be finite numbers; got NaN or infinity"  # built, and from this source
)

__all__ = [
    "Kinematics",
    "PinocchioKinematics",
    "VectorKinematics",
    "cross3",
    "exp3",
    "frame_errors",
    "lengths",
    "log3",
    "motion_subspaces",
]


#: The identity placement (numpy's eye() costs microseconds a call).
EYE4 = np.eye(4)
EYE4.flags.writeable = False
EYE3 = np.eye(3)
EYE3.flags.writeable = False


#: Elements from which a batch's sums of three are cheaper as additions across poses than
#: as numpy's reduction of three numbers per pose (for a few poses the reverse).
_MANY = 512


def cross3(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Cross products of 3-vectors (..., 3), broadcasting (cheaper than ``np.cross``)."""
    a0, a1, a2 = a[..., 0], a[..., 1], a[..., 2]
    b0, b1, b2 = b[..., 0], b[..., 1], b[..., 2]
    # Written into one array: np.stack costs more than the products for small stacks.
    first = a1 * b2 - a2 * b1
    out = np.empty(first.shape + (3,))
    out[..., 0] = first
    out[..., 1] = a2 * b0 - a0 * b2
    out[..., 2] = a0 * b1 - a1 * b0
    return out


def lengths(v: np.ndarray, axis: int = -1) -> np.ndarray:
    """Euclidean lengths of vectors along ``axis``.

    ``np.linalg.norm``'s own formula (the square root of the summed squares, the same
    numbers bit for bit) without its argument handling, which costs more than the sum
    for one pose. Vectors of three are summed as numpy's reduction sums them (left to
    right; squares have no −0 to lose), in two additions across the poses rather than a
    reduction of three numbers per pose, which costs several times more.
    """
    if v.shape[axis] == 3 and v.size >= _MANY:
        if axis in (-1, v.ndim - 1):
            a, b, c = v[..., 0], v[..., 1], v[..., 2]
        else:
            a, b, c = np.moveaxis(v, axis, 0)  # views
        return np.sqrt((a * a + b * b) + c * c)
    return np.sqrt(np.add.reduce(v * v, axis=axis))


def exp3(r: np.ndarray) -> np.ndarray:
    """Rotation matrices exp([r]×) of rotation vectors r (..., 3) [rad] (Rodrigues).

    R = cos θ I + (sin θ/θ) [r]× + ((1 − cos θ)/θ²) r rᵀ, written entry by entry, the
    coefficients' series below θ = 1e-8 rad where the quotients lose their digits.
    Compiled (``boomkit/_kernels.h``, the engine's own), vector by vector.
    """
    r = np.asarray(r, dtype=float)
    out = np.empty(r.shape[:-1] + (3, 3))
    _kernels.exp3(np.ascontiguousarray(r), out)
    return out


def log3(rot: np.ndarray) -> np.ndarray:
    """Rotation vectors of rotation matrices (..., 3, 3), angles below π.

    θ = arccos((trace − 1)/2) (the trace summed left to right, the cosine clipped to
    [−1, 1]) times the skew part's vector over 2 sin θ; the series 1/2 + θ²/12 below
    θ = 1e-8 rad. Compiled (``boomkit/_kernels.c``), matrix by matrix.
    """
    out = np.empty(rot.shape[:-1])
    _kernels.log3(np.ascontiguousarray(rot, dtype=float), out)
    return out


def frame_errors(
    p_t: np.ndarray, r_t: np.ndarray, p: np.ndarray, r: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """How far frames are from their targets: position and orientation errors, and lengths.

    Args:
        p_t: target positions [m], (n, 3).
        r_t: target rotations, (n, 3, 3).
        p: the frames' positions [m], (n, 3).
        r: their rotations, (n, 3, 3).

    Returns:
        e_p = p_t − p [m] (n, 3) and its lengths (n,); e_o = log3(r_t rᵀ) [rad] (n, 3),
        the rotation taking the frame onto its target in base axes, and its lengths (n,).
    """
    n = p_t.shape[0]
    e_p, e_o = np.empty((n, 3)), np.empty((n, 3))
    e_p_norm, e_o_norm = np.empty(n), np.empty(n)
    _kernels.frame_errors(
        np.ascontiguousarray(p_t, dtype=float),
        np.ascontiguousarray(r_t, dtype=float),
        np.ascontiguousarray(p, dtype=float),
        np.ascontiguousarray(r, dtype=float),
        e_p,
        e_p_norm,
        e_o,
        e_o_norm,
    )
    return e_p, e_p_norm, e_o, e_o_norm


def motion_subspaces(model: pin.Model) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Each joint's motion subspace in its own frame, read from Pinocchio's joint Jacobian.

    Returns:
        ``revolute`` (njoints,) bool; ``subspace`` (njoints, 6) as (linear, angular),
        a unit axis in one half; ``column`` (njoints,), the joint's index in q.

    Raises:
        BoomkitError: a joint is neither a pure rotation nor a pure translation.
    """
    nj = model.njoints
    data = model.createData()
    pin.computeJointJacobians(model, data, pin.neutral(model))
    subspace = np.zeros((nj, 6))
    revolute = np.zeros(nj, dtype=bool)
    column = np.zeros(nj, dtype=int)
    for i in range(1, nj):
        col = model.idx_vs[i]
        # A 6 × 1 Jacobian comes back from Boost.Python as a vector: reshape it.
        s = np.reshape(pin.getJointJacobian(model, data, i, pin.LOCAL), (6, -1))[:, col]
        lin, ang = np.linalg.norm(s[:3]), np.linalg.norm(s[3:])
        if lin < 1e-12 and abs(ang - 1) < 1e-12:
            revolute[i] = True
        elif not (ang < 1e-12 and abs(lin - 1) < 1e-12):
            raise BoomkitError(
                f"joint '{model.names[i]}' ({model.joints[i].shortname()}) is neither a "
                "rotation nor a translation; boomkit handles revolute and prismatic joints"
            )
        subspace[i] = s
        column[i] = col
    return revolute, subspace, column


class Kinematics(Protocol):
    """The interface both backends implement."""

    model: pin.Model

    def placements(self, q: np.ndarray, check: bool = False) -> tuple[np.ndarray, np.ndarray]:
        """``liMi`` and ``oMi`` of every joint (universe first), both (n, njoints, 4, 4).

        With ``check``, a joint value that is not a finite number raises
        :class:`~boomkit.errors.PoseError` (:data:`NOT_FINITE`).
        """
        ...

    def statics(
        self, q: np.ndarray, liMi: np.ndarray, oMi: np.ndarray, fext: np.ndarray | None
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Gravity torques g(q), static torques and joint wrenches at ``q`` (n, nv).

        Args:
            q: joint values [rad] or [m], (n, nv).
            liMi: the joint placements of :meth:`placements` at ``q``, relative to
                their parents.
            oMi: the joint placements relative to the base.
            fext: external wrenches on each joint's body, in its joint frame, (n,
                njoints, 6) [N, N·m]; ``None`` for none.

        Returns:
            g(q) (n, nv) [N·m or N]; the torques holding gravity and ``fext`` (n, nv); and
            the wrench each joint transmits to its subtree in its own frame, (force,
            moment), (n, njoints, 6) — Pinocchio's ``data.f`` after RNEA with ``fext``.
        """
        ...


class PinocchioKinematics:
    """Pinocchio, pose by pose: the reference backend.

    Args:
        model: the model (it is never modified).
    """

    def __init__(self, model: pin.Model) -> None:
        self.model = model
        self._local = threading.local()
        self._zero = np.zeros(model.nv)
        self._neutral = pin.neutral(model)
        self._continuous = model.nq != model.nv

    @property
    def data(self) -> pin.Data:
        """This thread's scratch data."""
        data = getattr(self._local, "data", None)
        if data is None:
            data = self._local.data = self.model.createData()
        return data

    def configuration(self, q: np.ndarray) -> np.ndarray:
        """Pinocchio configuration vector (nq,) of joint values (nv,)."""
        if self._continuous:
            return pin.integrate(self.model, self._neutral, q)
        return np.asarray(q, dtype=float)

    def placements(self, q: np.ndarray, check: bool = False) -> tuple[np.ndarray, np.ndarray]:
        """``liMi`` and ``oMi``, (n, njoints, 4, 4); ``check`` as :class:`Kinematics`'."""
        if check and not np.isfinite(q).all():
            raise PoseError(NOT_FINITE)
        model, data = self.model, self.data
        n, nj = q.shape[0], model.njoints
        liMi = np.empty((n, nj, 4, 4))
        oMi = np.empty((n, nj, 4, 4))
        for k in range(n):
            pin.forwardKinematics(model, data, self.configuration(q[k]))
            for i in range(nj):
                liMi[k, i] = data.liMi[i].homogeneous
                oMi[k, i] = data.oMi[i].homogeneous
        liMi[:, 0] = EYE4
        return liMi, oMi

    def statics(
        self, q: np.ndarray, liMi: np.ndarray, oMi: np.ndarray, fext: np.ndarray | None
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """g(q), static torques and joint wrenches (see :class:`Kinematics`)."""
        model, data, zero = self.model, self.data, self._zero
        n, nj = q.shape[0], model.njoints
        gravity = np.empty((n, model.nv))
        static = np.empty((n, model.nv))
        wrench = np.zeros((n, nj, 6))
        for k in range(n):
            qk = self.configuration(q[k])
            if fext is None:
                gravity[k] = pin.rnea(model, data, qk, zero, zero)
                static[k] = gravity[k]
            else:
                gravity[k] = pin.computeGeneralizedGravity(model, data, qk)
                forces = [pin.Force(fext[k, i]) for i in range(nj)]
                static[k] = pin.rnea(model, data, qk, zero, zero, forces)
            for i in range(1, nj):
                wrench[k, i] = data.f[i].vector
        return gravity, static, wrench


class VectorKinematics:
    """The same model evaluated by compiled kernels across poses (see the module docstring).

    Args:
        model: the model, read once (never modified).

    Raises:
        BoomkitError: a joint is neither a pure rotation nor a pure translation.
    """

    def __init__(self, model: pin.Model) -> None:
        self.model = model
        self.nj = model.njoints
        self.nv = model.nv
        self.parents = [int(p) for p in model.parents]
        self.placement0 = np.array([m.homogeneous for m in model.jointPlacements])
        self.gravity = np.array(model.gravity.linear)
        self.mass = np.array([model.inertias[i].mass for i in range(self.nj)])
        self.com = np.array([model.inertias[i].lever for i in range(self.nj)])
        self.revolute, self.subspace, self.column = motion_subspaces(model)
        # What the kernels read (boomkit/_kernels.c): int64 indices, each joint's axis
        # (angular for a revolute joint, linear for a prismatic one).
        self._parents = np.array(self.parents, dtype=np.int64)
        self._column = self.column.astype(np.int64)
        self._revolute = self.revolute.astype(np.int64)
        self._axis = np.ascontiguousarray(
            np.where(self.revolute[:, None], self.subspace[:, 3:], self.subspace[:, :3])
        )

    def placements(self, q: np.ndarray, check: bool = False) -> tuple[np.ndarray, np.ndarray]:
        """``liMi`` and ``oMi``, (n, njoints, 4, 4); ``check`` as :class:`Kinematics`'.

        The kernel says whether q is finite as it reads it: the check costs no pass of
        its own.
        """
        n = q.shape[0]
        liMi = np.empty((n, self.nj, 4, 4))
        oMi = np.empty((n, self.nj, 4, 4))
        finite = _kernels.placements(
            np.ascontiguousarray(q, dtype=float),
            self._column,
            self._revolute,
            self._axis,
            self.placement0,
            self._parents,
            liMi,
            oMi,
        )
        if check and not finite:
            raise PoseError(NOT_FINITE)
        return liMi, oMi

    def statics(
        self, q: np.ndarray, liMi: np.ndarray, oMi: np.ndarray, fext: np.ndarray | None
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """g(q), static torques and joint wrenches (see :class:`Kinematics`)."""
        n = q.shape[0]
        gravity = np.empty((n, self.nv))
        static = np.empty((n, self.nv))
        wrench = np.empty((n, self.nj, 6))
        _kernels.statics(
            np.ascontiguousarray(liMi),
            np.ascontiguousarray(oMi),
            self.gravity,
            self.mass,
            self.com,
            self.subspace,
            self._column,
            self._parents,
            None if fext is None else np.ascontiguousarray(fext, dtype=float),
            gravity,
            static,
            wrench,
        )
        return gravity, static, wrench
