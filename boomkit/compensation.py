"""Compensation: the joint angles to command so that the bent boom's endpoint is on target.

Three methods:

* ``none``: command the target angles; the residual is the deviation.
* ``paper``: the paper's independent joint compensation (equation (1)): every
  flexible link's joint is turned by Δθᵢ = wᵢ/Lᵢ, wᵢ the cantilever deflection of the
  link's tip relative to the tangent at its own base, computed at the target pose and
  applied once; a slewing joint takes the sideways deviation (wind, side loads) that
  the luffing joints cannot, by −(deviation · t)/|t|², t its motion of the endpoint.
  It re-aims each chord but leaves the rotation of each tip tangent to accumulate in
  the distal links, and ignores that the boom bends differently at the
  commanded angles: both leave a residual.
* ``exact``: Newton iteration on the deflected chain until its endpoint is the rigid
  target: the position first, then, in the joints' remaining freedom, the orientation
  of the endpoint frame (for a slewing joint and three luffing joints: the direction of
  the last link in the boom plane, a square problem). The deflection is re-evaluated
  at every iterate.

The Jacobian of the exact method is Pinocchio's frame Jacobian of the *deflected*
chain with its section transforms held fixed. The neglected part, the change of the
deflection itself with q, is of the order of deviation / boom length (≈ 1 % for a 24 m
boom sagging 0.18 m) relative to the rigid Jacobian, so each iteration divides the
error by about a hundred; four or five iterations reach 0.1 µm. The tests check the
iteration counts.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Protocol

import numpy as np
import pinocchio as pin

from boomkit.beam import tip_response
from boomkit.boom import Boom
from boomkit.deflection import Shape
from boomkit.errors import BoomkitError
from boomkit.model import Load

__all__ = [
    "METHODS",
    "Compensation",
    "ShapeSource",
    "compensate",
    "prioritised_step",
    "slewing_joints",
]

METHODS = ("exact", "paper", "none")

#: Stop when the endpoint is this close to the target [m] …
POSITION_TOL = 1e-7
#: … and the orientation this close, or no longer reachable [rad].
ORIENTATION_TOL = 1e-9
MAX_ITERATIONS = 30
#: Largest change of any joint in one Newton step [rad].
MAX_STEP = 0.1


class ShapeSource(Protocol):
    """Where the deflected shapes come from, when not from the beam model."""

    def shapes(self, q: np.ndarray, load: Load | None, frame: str | None) -> list[Shape]:
        """The shape of every flexible link at joint values ``q``."""
        ...


@dataclass(frozen=True)
class Compensation:
    """A compensated command and what it achieves.

    Attributes:
        method: ``exact``, ``paper`` or ``none``.
        source: ``model`` or ``sensors`` (where the deflection used for the command came from).
        joint_names: names of the joints of q.
        q_target: the target joint values (whose rigid endpoint is the target), (nv,).
        q_command: the commanded joint values, (nv,).
        endpoint_target: the rigid endpoint at ``q_target``, base frame [m], (3,).
        endpoint_compensated: the deflected endpoint at ``q_command`` (always from the
            beam model, whatever the source), base frame [m], (3,).
        orientation_residual: angle between the endpoint frame's rigid target
            orientation and its compensated orientation [rad].
        iterations: Newton iterations (1 for ``paper``, 0 for ``none``).
        limited: names of joints clamped to their range.
        unmet: parts of the task the joints could not meet (``"position"``,
            ``"orientation"``), empty when all were met.
    """

    method: str
    source: str
    joint_names: tuple[str, ...]
    q_target: np.ndarray
    q_command: np.ndarray
    endpoint_target: np.ndarray
    endpoint_compensated: np.ndarray
    orientation_residual: float
    iterations: int
    limited: tuple[str, ...]
    unmet: tuple[str, ...]

    def __post_init__(self) -> None:
        n = len(self.joint_names)
        for name, shape in (
            ("q_target", (n,)),
            ("q_command", (n,)),
            ("endpoint_target", (3,)),
            ("endpoint_compensated", (3,)),
        ):
            if np.shape(getattr(self, name)) != shape:
                raise ValueError(f"Compensation.{name} must have shape {shape}")

    @property
    def dq(self) -> np.ndarray:
        """Commanded − target joint values [rad], (nv,)."""
        return self.q_command - self.q_target

    @property
    def residual(self) -> float:
        """|compensated endpoint − target| [m]."""
        return float(np.linalg.norm(self.endpoint_compensated - self.endpoint_target))


def _clamp(boom: Boom, q: np.ndarray, free: np.ndarray, limited: list[str]) -> np.ndarray:
    low, high = boom.lower, boom.upper
    out = np.clip(q, low, high)
    for k in np.flatnonzero((out != q) & free):
        free[k] = False
        limited.append(boom.joint_names[k])
    return out


def _paper_dq(
    boom: Boom, q: np.ndarray, load: Load | None, frame: str | None, source
) -> np.ndarray:
    """Δθᵢ = wᵢ/Lᵢ on each flexible link's joint, from the model or the sensors."""
    dq = np.zeros(len(boom.joint_names))
    state = boom.pose(q, load=load, frame=frame, allow_outside_limits=True)
    spans = [item.length for item in state.links]
    if source is None:
        v_tips = [tip_response(item.stiffness, item.load)[0][1] for item in state.links]
    else:
        shapes = source.shapes(q, load, frame)
        v_tips = [
            shape(np.array([span])).displacement[0, 1]
            for shape, span in zip(shapes, spans, strict=True)
        ]
    types = boom.boom_model.urdf.joint_map
    for flex, v, span in zip(boom.flex_links, v_tips, spans, strict=True):
        if types[flex.joint_name].type != "prismatic":
            # The joint turns the chord about its axis; re-aim it by −v/L (luff up for a sag).
            dq[flex.joint_id - 1] += -v / span
    for col, slew in enumerate(slewing_joints(boom)):
        if slew:
            # Luffing joints cannot undo a sideways deviation; the slewing joint turns the
            # endpoint along t = a × (p − o), so it takes −(deviation · t)/|t|².
            oMi = state.oMi_rigid[col + 1]
            axis = oMi[:3, :3] @ boom.boom_model.joint_axes[col]
            t = np.cross(axis, state.endpoint_rigid - oMi[:3, 3])
            if t @ t > 1e-12:
                dq[col] += -(state.deviation_vector @ t) / (t @ t)
    return dq


def slewing_joints(boom: Boom) -> np.ndarray:
    """Revolute joints of q about a vertical axis that carry no flexible link, (nv,) bool."""
    flexible = {f.joint_id - 1 for f in boom.flex_links}
    types = boom.boom_model.urdf.joint_map
    out = np.zeros(len(boom.joint_names), dtype=bool)
    for col, name in enumerate(boom.joint_names):
        axis = boom.boom_model.joint_axes[col]
        # Vertical in the joint's own frame at rest; a slewing joint sits on the base.
        out[col] = col not in flexible and types[name].type != "prismatic" and abs(axis[2]) > 0.99
    return out


def compensate(
    boom: Boom,
    q: object,
    method: str = "exact",
    load: Load | None = None,
    frame: str | None = None,
    source: ShapeSource | None = None,
    allow_outside_limits: bool = False,
) -> Compensation:
    """Joint values to command so that the deflected endpoint reaches the rigid target.

    Args:
        boom: the boom.
        q: target joint values [rad] ([m] for prismatic joints), (nv,).
        method: ``exact``, ``paper`` or ``none``.
        load: the load case.
        frame: the endpoint frame; the boom's default when ``None``.
        source: where the deflection comes from while computing the command
            (e.g. :class:`boomkit.sensors.SensorSource`); the beam model when ``None``.
            The result is always evaluated with the beam model.
        allow_outside_limits: accept a target outside the joint ranges.

    Returns:
        The compensation.
    """
    if method not in METHODS:
        raise BoomkitError(
            f"unknown compensation method '{method}'; use one of {', '.join(METHODS)}"
        )
    q_t = boom.check_q(q, allow_outside_limits)
    frame = frame or boom.default_frame
    target = boom.rigid_frame(q_t, frame)
    p_t, R_t = target.translation.copy(), target.rotation.copy()
    free = np.ones(q_t.size, dtype=bool)
    limited: list[str] = []
    iterations = 0
    if method == "none":
        q_c = q_t.copy()
    elif method == "paper":
        q_c = _clamp(boom, q_t + _paper_dq(boom, q_t, load, frame, source), free, limited)
        iterations = 1
    else:
        q_c, iterations = _exact(boom, q_t, p_t, R_t, load, frame, source, free, limited)
    final = boom.deflected_frame(q_c, load, frame)
    orientation = float(np.linalg.norm(pin.log3(R_t @ final.rotation.T)))
    position = float(np.linalg.norm(final.translation - p_t))
    unmet = []
    if method == "exact" and position > 10 * POSITION_TOL:
        unmet.append("position")
    if method == "exact" and orientation > 1e-6:
        unmet.append("orientation")
    return Compensation(
        method=method,
        source="model" if source is None else "sensors",
        joint_names=boom.joint_names,
        q_target=q_t,
        q_command=q_c,
        endpoint_target=p_t,
        endpoint_compensated=final.translation.copy(),
        orientation_residual=orientation,
        iterations=iterations,
        limited=tuple(limited),
        unmet=tuple(unmet),
    )


def _exact(
    boom: Boom,
    q_t: np.ndarray,
    p_t: np.ndarray,
    R_t: np.ndarray,
    load: Load | None,
    frame: str,
    source: ShapeSource | None,
    free: np.ndarray,
    limited: list[str],
) -> tuple[np.ndarray, int]:
    case = boom.case(load, frame)
    fid = case.statics.frame_id
    q = q_t.copy()
    previous = np.inf
    for iteration in range(1, MAX_ITERATIONS + 1):
        shapes = None if source is None else source.shapes(q, load, frame)
        oMf = boom.deflected_frame(q, load, frame, shapes)
        e_p = p_t - oMf.translation
        e_o = pin.log3(R_t @ oMf.rotation.T)
        if np.linalg.norm(e_p) < POSITION_TOL and (
            np.linalg.norm(e_o) < ORIENTATION_TOL or abs(previous - np.linalg.norm(e_o)) < 1e-12
        ):
            return q, iteration - 1
        previous = float(np.linalg.norm(e_o))
        dmodel, ddata = case.deflector.model, case.deflector.data
        jac = pin.computeFrameJacobian(
            dmodel, ddata, boom.to_pinocchio(q), fid, pin.LOCAL_WORLD_ALIGNED
        )[:, free]
        jp, jo = jac[:3], jac[3:]
        dq = prioritised_step(jp[None], jo[None], e_p[None], e_o[None])[0]
        step = np.zeros_like(q)
        step[free] = dq
        q = _clamp(boom, q + step, free, limited)
        if not free.any():
            return q, iteration
    return q, MAX_ITERATIONS


def _solve(a: np.ndarray, b: np.ndarray, tol: float) -> tuple[np.ndarray, np.ndarray]:
    """Minimum-norm least-squares solutions of a x = b for stacks, and each row space.

    Singular values below ``tol`` (absolute) count as zero.

    Returns:
        x (n, nv), and the projector onto the null space of each a, (n, nv, nv).
    """
    u, sv, vt = np.linalg.svd(a, full_matrices=True)
    keep = sv > tol
    coef = np.where(
        keep, np.einsum("nij,ni->nj", u[..., : sv.shape[1]], b) / np.where(keep, sv, 1.0), 0.0
    )
    x = np.einsum("nk,nkj->nj", coef, vt[:, : sv.shape[1]])
    rows = vt[:, : sv.shape[1]] * keep[..., None]
    null = np.eye(a.shape[2]) - np.einsum("nki,nkj->nij", rows, rows)
    return x, null


def prioritised_step(
    jp: np.ndarray, jo: np.ndarray, e_p: np.ndarray, e_o: np.ndarray
) -> np.ndarray:
    """Newton steps for stacks: position first, orientation in the null space it leaves.

    Directions that barely move the orientation (singular values of the null-space
    block under 1e-3 rad per rad) are left out: bending tilts the joint axes slightly,
    and chasing, say, a roll error with them would take huge joint motions. Each step
    is capped at 0.1 rad per joint, a trust region for the frozen-deflection Jacobian.
    """
    scale = max(float(np.abs(jp).max(initial=0.0)), 1.0)
    dq, null = _solve(jp, e_p, 1e-10 * scale)
    residual = e_o - np.einsum("nij,nj->ni", jo, dq)
    z, _ = _solve(jo @ null, residual, 1e-3)
    step = dq + np.einsum("nij,nj->ni", null, z)
    largest = np.abs(step).max(axis=1, keepdims=True)
    return step * np.minimum(1.0, MAX_STEP / np.maximum(largest, 1e-300))
