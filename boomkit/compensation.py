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

The Jacobian of the exact method is the frame Jacobian of the *deflected* chain with
its section transforms held fixed (Pinocchio's, on the deflected model; the tests
compare). The neglected part, the change of the deflection itself with q, is of the
order of deviation / boom length (≈ 1 % for a 24 m boom sagging 0.18 m) relative to
the rigid Jacobian, so each iteration divides the error by about a hundred; four or
five iterations reach 0.1 µm.

Everything here works on n poses at once through :class:`~boomkit.deflection.Engine`;
:func:`compensate` is the single-pose form. Every threshold is per pose: a pose's
answer does not depend on the poses that share its batch.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property
from typing import Protocol

import numpy as np

from boomkit import _newton, arguments
from boomkit.deflection import Engine, Shape
from boomkit.errors import ArgumentError, BoomkitError, ImplausibleDeflection
from boomkit.kinematics import frame_errors, lengths
from boomkit.model import BoomModel, Load
from boomkit.states import DEFAULT_THEORY, BatchState, check_shapes
from boomkit.theories import Evaluation

__all__ = [
    "METHODS",
    "BatchCompensation",
    "BoomLike",
    "Compensation",
    "ShapeSource",
    "compensate",
    "compensate_batch",
    "compensation_result",
    "exact_newton",
    "free_directions",
    "prioritised_step",
    "slewing_joints",
    "unmet_tasks",
]

METHODS = ("exact", "paper", "none")

#: Stop when the endpoint is this close to the target [m] …
POSITION_TOL = 1e-7
#: … and the orientation this close, or no longer reachable [rad].
ORIENTATION_TOL = 1e-9
MAX_ITERATIONS = 30
#: Largest change of any joint in one Newton step [rad].
MAX_STEP = 0.1
#: Singular values of the position Jacobian below this fraction of its largest entry
#: count as zero (a singular pose) …
POSITION_RCOND = 1e-10
#: … and of the orientation block in the position's null space below this [rad/rad]:
#: bending tilts the joint axes slightly, and chasing, say, a roll error with them
#: would take huge joint motions.
ORIENTATION_FLOOR = 1e-3


class ShapeSource(Protocol):
    """Where the deflected shapes come from, when not from the beam model."""

    def shapes(self, engine: Engine, q: np.ndarray, index: np.ndarray) -> list[Shape]:
        """The shape of every flexible link at joint values ``q`` (n, nv).

        ``index`` (n,) says which of the poses being compensated these are.
        """
        ...


class BoomLike(Protocol):
    """What the functions on single poses need of a :class:`boomkit.Boom`."""

    boom_model: BoomModel

    def check_q(self, q: object, allow_outside_limits: bool = False) -> np.ndarray:
        """Validated joint values (see :meth:`boomkit.Boom.check_q`)."""
        ...

    def engine(
        self,
        load: Load | None = None,
        frame: str | None = None,
        backend: str = "vector",
        theory: str = DEFAULT_THEORY,
    ) -> Engine:
        """The engine of a load case (see :meth:`boomkit.Boom.engine`)."""
        ...


@dataclass(frozen=True)
class BatchCompensation:
    """Compensated commands of n poses (see :class:`Compensation`).

    Attributes:
        method: ``exact``, ``paper`` or ``none``.
        q_target: target joint values [rad], (n, nv).
        q_command: commanded joint values [rad], (n, nv).
        endpoint_target: rigid endpoint at the target [m], (n, 3).
        endpoint_compensated: deflected endpoint at the command [m], (n, 3).
        orientation_residual: endpoint frame orientation error [rad], (n,).
        iterations: Newton iterations per pose, (n,).
        limited: joints clamped to their range, (n, nv) bool.
        unmet_position: the position could not be met, (n,) bool.
        unmet_orientation: the orientation could not be met, (n,) bool.
    """

    method: str
    q_target: np.ndarray
    q_command: np.ndarray
    endpoint_target: np.ndarray
    endpoint_compensated: np.ndarray
    orientation_residual: np.ndarray
    iterations: np.ndarray
    limited: np.ndarray
    unmet_position: np.ndarray
    unmet_orientation: np.ndarray

    def __post_init__(self) -> None:
        n, nv = np.shape(self.q_target)
        check_shapes(
            self,
            {
                "q_command": (n, nv),
                "endpoint_target": (n, 3),
                "endpoint_compensated": (n, 3),
                "orientation_residual": (n,),
                "iterations": (n,),
                "limited": (n, nv),
            },
        )

    @property
    def dq(self) -> np.ndarray:
        """Commanded − target [rad], (n, nv)."""
        return self.q_command - self.q_target

    @cached_property
    def residual(self) -> np.ndarray:
        """|compensated − target| [m], (n,)."""
        return lengths(self.endpoint_compensated - self.endpoint_target, axis=1)

    @classmethod
    def trusted(cls, residual: np.ndarray | None = None, **fields: object) -> BatchCompensation:
        """Commands the compensation has made, shaped by construction: unchecked.

        Args:
            residual: :attr:`residual`, where the caller has it already.
            **fields: every field.
        """
        out = object.__new__(cls)
        out.__dict__.update(fields)  # frozen: not through __setattr__
        if residual is not None:
            out.__dict__["residual"] = residual
        return out


@dataclass(frozen=True)
class Compensation:
    """A compensated command and what it achieves.

    Attributes:
        method: ``exact``, ``paper`` or ``none``.
        source: ``model`` or ``sensors`` (where the deflection used for the command came from).
        theory: the statics the command was computed on and evaluated with.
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
        orientation_task: whether the joints leave freedom for the endpoint's orientation
            beyond its position (more than three joints).
    """

    method: str
    source: str
    theory: str
    joint_names: tuple[str, ...]
    q_target: np.ndarray
    q_command: np.ndarray
    endpoint_target: np.ndarray
    endpoint_compensated: np.ndarray
    orientation_residual: float
    iterations: int
    limited: tuple[str, ...]
    unmet: tuple[str, ...]
    orientation_task: bool = True

    def __post_init__(self) -> None:
        n = len(self.joint_names)
        check_shapes(
            self,
            {
                "q_target": (n,),
                "q_command": (n,),
                "endpoint_target": (3,),
                "endpoint_compensated": (3,),
            },
        )

    @property
    def dq(self) -> np.ndarray:
        """Commanded − target joint values [rad], (nv,)."""
        return self.q_command - self.q_target

    @property
    def residual(self) -> float:
        """|compensated endpoint − target| [m]."""
        return float(np.linalg.norm(self.endpoint_compensated - self.endpoint_target))

    def to_dict(self) -> dict[str, object]:
        """The JSON form, SI units."""
        return {
            "method": self.method,
            "source": self.source,
            "theory": self.theory,
            "q_command": self.q_command.tolist(),
            "dq": self.dq.tolist(),
            "residual": self.residual,
            "orientation_residual": self.orientation_residual,
            "iterations": self.iterations,
            "limited": list(self.limited),
            "unmet": list(self.unmet),
            "orientation_task": self.orientation_task,
        }


def exact_orientation_task(joints: int) -> bool:
    """Whether ``exact`` has an orientation task: only beyond the 3 joints of the position."""
    return joints > 3


def slewing_joints(boom: BoomModel) -> np.ndarray:
    """Revolute joints of q about a vertical axis that carry no flexible link, (nv,) bool."""
    flexible = {f.joint_id - 1 for f in boom.flex_links}
    out = np.zeros(len(boom.joint_names), dtype=bool)
    for col, kind in enumerate(boom.joint_types):
        axis = boom.joint_axes[col]
        # Vertical in the joint's own frame at rest; a slewing joint sits on the base.
        out[col] = col not in flexible and kind != "prismatic" and abs(axis[2]) > 0.99
    return out


def prioritised_step(
    jp: np.ndarray, jo: np.ndarray, e_p: np.ndarray, e_o: np.ndarray
) -> np.ndarray:
    """Newton steps for stacks: position first, orientation in the null space it leaves.

    Directions that barely move the orientation (singular values of the null-space
    block under :data:`ORIENTATION_FLOOR`) are left out. Each step is capped at
    :data:`MAX_STEP` per joint, a trust region for the frozen-deflection Jacobian.
    With one joint motion beyond the position's three (a slew and three luffing
    joints), where the position has full rank, the orientation block in its null space
    is of rank one: its pseudo-inverse is its transpose over its squared Frobenius norm.
    Compiled (``boomkit/_newton.c``), pose by pose; the solves are
    :func:`~boomkit.min_norm.min_norm`'s.

    Args:
        jp: position Jacobians (n, 3, nv) [m/rad].
        jo: orientation Jacobians (n, 3, nv) [rad/rad].
        e_p: position errors (n, 3) [m].
        e_o: orientation errors (n, 3) [rad].

    Returns:
        Joint steps (n, nv) [rad].
    """
    n, _, nv = jp.shape
    step = np.empty((n, nv))
    _newton.prioritised_step(
        np.ascontiguousarray(jp, dtype=float),
        np.ascontiguousarray(jo, dtype=float),
        np.ascontiguousarray(e_p, dtype=float),
        np.ascontiguousarray(e_o, dtype=float),
        POSITION_RCOND,
        ORIENTATION_FLOOR,
        MAX_STEP,
        step,
    )
    return step


def free_directions(jac: np.ndarray) -> np.ndarray:
    """Projectors onto the joint motions :func:`prioritised_step` leaves free, (n, nv, nv).

    Those that move neither the position nor (beyond :data:`ORIENTATION_FLOOR`) the
    orientation: the redundancy of a boom with more luffing joints than the position
    and the pitch of its last link take (none for a slew and three luffing joints).

    The projector N L N, N onto the null space of the position rows (as
    :func:`prioritised_step` drops their singular values) and L onto that of the
    orientation rows in it: ``L`` keeps the position's row space as well, so the free
    motions are its part in the position's null space. One kernel call
    (``free_directions`` in boomkit/_newton.c), pose by pose.

    Args:
        jac: the endpoint Jacobians (n, 6, nv).
    """
    n, _, nv = jac.shape
    out = np.empty((n, nv, nv))
    _newton.free_directions(
        np.ascontiguousarray(jac, dtype=float), POSITION_RCOND, ORIENTATION_FLOOR, out
    )
    return out


def _clamp(
    q: np.ndarray, lower: np.ndarray, upper: np.ndarray, free: np.ndarray, limited: np.ndarray
) -> np.ndarray:
    """Clip to the joint ranges; joints that hit a limit are no longer free."""
    out = np.clip(q, lower, upper)
    hit = (out != q) & free
    free[hit] = False
    limited[hit] = True
    return out


def _evaluate(
    engine: Engine, q: np.ndarray, source: ShapeSource | None, index: np.ndarray
) -> Evaluation:
    shapes = None if source is None else source.shapes(engine, q, index)
    # The iterates of a compensation lie mdeg from its target pose, which is probed for
    # buckling already (Engine.evaluate's check_buckling): not each of them again; and
    # only their deflected chains are read (Engine.deflected_endpoint), not a BatchState.
    return engine.evaluation(q, shapes=shapes, check_buckling=False)


def _paper_dq(engine: Engine, target: BatchState, source: ShapeSource | None) -> np.ndarray:
    """Δθᵢ = wᵢ/Lᵢ on each flexible link's joint, from the model or the sensors."""
    boom = engine.boom
    dq = np.zeros_like(target.q)
    if source is None:
        v_tip = target.tip_displacement[:, :, 1]
    else:
        shapes = source.shapes(engine, target.q, np.arange(target.q.shape[0]))
        v_tip = np.stack(
            [shape(target.spans[:, k : k + 1])[0][:, 0, 1] for k, shape in enumerate(shapes)],
            axis=1,
        ).reshape(target.spans.shape)
    prismatic = boom.prismatic
    for k, t in enumerate(engine.tables):
        col = t.link.joint_id - 1
        if not prismatic[col]:
            # The joint turns the chord about its axis; re-aim it by −v/L (luff up for a sag).
            dq[:, col] += -v_tip[:, k] / target.spans[:, k]
    deviation = target.deviation_vector
    for col in np.flatnonzero(slewing_joints(boom)):
        # Luffing joints cannot undo a sideways deviation; the slewing joint turns the
        # endpoint along t = a × (p − o), so it takes −(deviation · t)/|t|².
        oMi = target.oMi_rigid[:, col + 1]
        axis = oMi[:, :3, :3] @ boom.joint_axes[col]
        t = np.cross(axis, target.endpoint_rigid - oMi[:, :3, 3])
        tt = np.einsum("ni,ni->n", t, t)
        moving = tt > 1e-12
        dq[:, col] += np.where(
            moving, -np.einsum("ni,ni->n", deviation, t) / np.where(moving, tt, 1.0), 0.0
        )
    return dq


def _bounded_step(
    jac: np.ndarray,
    e_p: np.ndarray,
    e_o: np.ndarray,
    q: np.ndarray,
    rows: np.ndarray | None,
    free: np.ndarray,
    limited: np.ndarray,
    lower: np.ndarray,
    upper: np.ndarray,
) -> np.ndarray:
    """One Newton step within the joint ranges: the joints it would take beyond them stop.

    A joint that the step would take past a limit is moved to the limit and frozen
    (``free`` and ``limited`` updated at ``rows``), and the step of the others is solved
    again for what is left of the error once it has moved — not the step computed as if
    it had gone on. At most one pass per joint. Compiled (``boomkit/_newton.c``), pose
    by pose, with :func:`prioritised_step`'s steps.

    Args:
        jac: the endpoint Jacobians (k, 6, nv) at ``q``.
        e_p: position errors (k, 3) [m].
        e_o: orientation errors (k, 3) [rad].
        q: the current joint values (k, nv) [rad].
        rows: which poses of ``free`` and ``limited`` these are, (k,); ``None``: all
            of them, in order (k = n).
        free: the joints still free to move, (n, nv) bool, updated.
        limited: the joints stopped at a limit, (n, nv) bool, updated.
        lower: the joint ranges' lower ends (nv,) [rad].
        upper: their upper ends (nv,) [rad].

    Returns:
        The new joint values (k, nv), within the ranges.
    """
    free_rows, limited_rows = (free, limited) if rows is None else (free[rows], limited[rows])
    out = np.empty_like(q)
    _newton.bounded_step(
        np.ascontiguousarray(jac),
        np.ascontiguousarray(e_p),
        np.ascontiguousarray(e_o),
        np.ascontiguousarray(q),
        free_rows,
        limited_rows,
        np.ascontiguousarray(lower, dtype=float),
        np.ascontiguousarray(upper, dtype=float),
        POSITION_RCOND,
        ORIENTATION_FLOOR,
        MAX_STEP,
        out,
    )
    if rows is not None:
        free[rows], limited[rows] = free_rows, limited_rows
    return out


def _exact(
    engine: Engine,
    target: BatchState,
    source: ShapeSource | None,
    free: np.ndarray,
    limited: np.ndarray,
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Newton on the deflected chain from the target; see :func:`exact_newton`."""
    q = target.q.copy()
    state = target
    if source is not None:
        state = engine.batch_state(_evaluate(engine, q, source, np.arange(q.shape[0])), False)
    q, iterations, final_p, final_r, _ = exact_newton(
        engine, target.endpoint_rigid, target.rotation_rigid, q, state, source, free, limited,
        keep_state=False,
    )  # fmt: skip
    return q, iterations, final_p, final_r


def exact_newton(
    engine: Engine,
    p_t: np.ndarray,
    r_t: np.ndarray,
    q: np.ndarray,
    state: BatchState | Evaluation,
    source: ShapeSource | None,
    free: np.ndarray,
    limited: np.ndarray,
    max_iterations: int = MAX_ITERATIONS,
    keep_state: bool = True,
    as_evaluation: bool = False,
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, BatchState | Evaluation | None]:
    """Newton on the deflected chain from ``q``.

    :func:`compensate_batch` starts it from the target; a control loop's
    :class:`~boomkit.compensator.Compensator` from its last answer (a warm start).

    Each pose's command is the one whose endpoint came nearest the target: a step that
    a joint limit cut short (the joint clamped, the others stepping as if it had moved)
    can leave the endpoint farther off than it started, and the iterations from there,
    with fewer joints, need not come back. Where the last iterate is farther off than
    the best one by more than :data:`POSITION_TOL`, the best one is the answer.

    Args:
        engine: the boom under its load case.
        p_t: the rigid target endpoints [m], (n, 3).
        r_t: the rigid target endpoint rotations, (n, 3, 3).
        q: where the iterations start [rad], (n, nv), within the ranges; updated.
        state: ``q`` evaluated (with the shapes of ``source``, if any): a state, or
            :meth:`~boomkit.deflection.Engine.evaluation`'s chain (made a state only
            when returned).
        source: where the deflection comes from; the beam model when ``None``.
        free: the joints free to move, (n, nv) bool, updated.
        limited: the joints stopped at a limit, (n, nv) bool, updated.
        max_iterations: the most Newton steps; a pose still short of the tolerances
            after them reports that many.
        keep_state: return the state at q (when there is one); ``False``: ``None``,
            for a caller that does not read it.
        as_evaluation: return the state at q as it was evaluated (an
            :class:`~boomkit.theories.Evaluation` when ``state`` or an iterate is one),
            not made a :class:`~boomkit.states.BatchState`: for a caller that reads
            only its deflected chain (a control loop's cycle).

    Returns:
        The commands q (n, nv), the Newton steps taken (n,), the deflected endpoint
        frames at q (n, 3) and (n, 3, 3), and the state at q when every pose ended on
        its last iterate in the same evaluation (a warm start's next starting state;
        ``None`` otherwise).
    """
    lower, upper = engine.boom.lower, engine.boom.upper
    q = np.ascontiguousarray(q, dtype=float)  # the kernels update it in place
    n = p_t.shape[0]
    # Filled in place rather than by np.full, whose argument handling costs a control
    # loop's cycle more than the filling.
    iterations = np.empty(n, dtype=np.int64)
    iterations.fill(max_iterations)
    final_p = np.empty((n, 3))
    final_r = np.empty((n, 3, 3))
    previous = np.empty(n)
    previous.fill(np.inf)
    active = np.arange(n)
    best_err = previous.copy()
    best_q, best_p, best_r = q.copy(), np.empty((n, 3)), np.empty((n, 3, 3))

    def remember(rows: np.ndarray, err: np.ndarray, p_d: np.ndarray, r_d: np.ndarray) -> None:
        better = err < best_err[rows]
        where = rows[better]
        best_err[where] = err[better]
        best_q[where] = q[where]
        best_p[where] = p_d[better]
        best_r[where] = r_d[better]

    def settle(rows: np.ndarray, err: np.ndarray) -> None:
        worse = rows[err > best_err[rows] + POSITION_TOL]
        if not worse.size:
            return
        q[worse] = best_q[worse]
        final_p[worse] = best_p[worse]
        final_r[worse] = best_r[worse]
        # A joint clamped only after the best iterate is not at its limit there.
        at_limit = (best_q[worse] <= lower) | (best_q[worse] >= upper)
        limited[worse] &= at_limit

    def wanted(last: BatchState | Evaluation) -> BatchState | Evaluation | None:
        """The state at q: the last evaluation when it is of all n poses at q."""
        if not keep_state or active.size != n:
            return None
        if last.q is not q and not np.array_equal(last.q, q):
            return None
        if as_evaluation or isinstance(last, BatchState):
            return last
        return engine.batch_state(last, False)

    whole: BatchState | Evaluation = state  # the last evaluation (of the poses iterating)
    # Only the endpoint frames and the joint placements of the state are read: those of
    # the poses still iterating are kept, not a selection of the whole state.
    if isinstance(state, BatchState):
        p_d, r_d, oMi_d = state.endpoint_deflected, state.rotation_deflected, state.oMi_deflected
    else:
        p_d, r_d, oMi_d = engine.deflected_endpoint(state)
    # The targets of the poses still iterating (a copy, as each selection of them is).
    p_ta, r_ta = p_t, r_t[active]
    for iteration in range(1, max_iterations + 1):
        # The iterate judged (done: the position within POSITION_TOL and the orientation
        # within ORIENTATION_TOL or no longer moving, or no joint free) and remembered
        # where it is the nearest yet; `previous` takes its orientation error. One call.
        k = active.size
        e_p, err, e_o, norm_o = np.empty((k, 3)), np.empty(k), np.empty((k, 3)), np.empty(k)
        done = np.empty(k, dtype=bool)
        _newton.judge(
            np.ascontiguousarray(p_ta), np.ascontiguousarray(r_ta), np.ascontiguousarray(p_d),
            np.ascontiguousarray(r_d), active, q, free, previous, best_err, best_q, best_p,
            best_r, POSITION_TOL, ORIENTATION_TOL, e_p, err, e_o, norm_o, done,
        )  # fmt: skip
        if iteration == 1 and done.all():
            # Every start meets the tolerances (a warm-started control cycle, as a rule):
            # it is the answer, its own nearest iterate; nothing else to keep.
            iterations.fill(0)
            return q, iterations, p_d, r_d, wanted(whole)
        if done.any():
            finished = active[done]
            iterations[finished] = iteration - 1
            final_p[finished] = p_d[done]
            final_r[finished] = r_d[done]
            settle(finished, err[done])
            keep = ~done
            if not keep.any():
                return q, iterations, final_p, final_r, wanted(whole)
            active, e_p, e_o = active[keep], e_p[keep], e_o[keep]
            p_d, oMi_d = p_d[keep], oMi_d[keep]
            p_ta, r_ta = p_ta[keep], r_ta[keep]
        q[active] = _bounded_step(
            engine.chain_jacobian(p_d, oMi_d), e_p, e_o, q[active], active, free, limited,
            lower, upper,
        )  # fmt: skip
        whole = _evaluate(engine, q[active], source, active)
        p_d, r_d, oMi_d = engine.deflected_endpoint(whole)
    final_p[active] = p_d
    final_r[active] = r_d
    err = lengths(p_ta - p_d, axis=1)
    remember(active, err, p_d, r_d)
    settle(active, err)
    return q, iterations, final_p, final_r, wanted(whole)


def check_method(method: object) -> None:
    """Refuse a method that is none of :data:`METHODS`, naming them."""
    if not isinstance(method, str) or method not in METHODS:
        raise BoomkitError(
            f"unknown compensation method {method!r}; use one of {', '.join(METHODS)}"
        )


def compensate_batch(
    engine: Engine,
    q: np.ndarray,
    method: str = "exact",
    source: ShapeSource | None = None,
    target: BatchState | None = None,
) -> BatchCompensation:
    """Compensated commands for target joint values ``q`` (n, nv) [rad], unchecked.

    Args:
        engine: the boom under its load case.
        q: target joint values, (n, nv).
        method: ``exact``, ``paper`` or ``none``.
        source: where the deflection comes from while computing the command
            (e.g. :class:`boomkit.sensors.SensorSource`); the beam model when ``None``.
            The result is always evaluated with the beam model.
        target: ``engine.evaluate(q)`` when the caller has it already.
    """
    check_method(method)
    q_t = np.asarray(q, dtype=float)
    if target is None:
        target = engine.evaluate(q_t, ratios=False)  # only its endpoints are read
    n, nv = q_t.shape
    free = np.ones((n, nv), dtype=bool)
    limited = np.zeros((n, nv), dtype=bool)
    iterations = np.zeros(n, dtype=int)
    if method == "none":
        q_c = q_t.copy()
        p_c, r_c = target.endpoint_deflected, target.rotation_deflected
    elif method == "paper":
        q_c = _clamp(
            q_t + _paper_dq(engine, target, source),
            engine.boom.lower,
            engine.boom.upper,
            free,
            limited,
        )
        iterations[:] = 1
        final = engine.evaluate(q_c, ratios=False)
        p_c, r_c = final.endpoint_deflected, final.rotation_deflected
    else:
        q_c, iterations, p_c, r_c = _exact(engine, target, source, free, limited)
        if source is not None:
            final = engine.evaluate(q_c, ratios=False)
            p_c, r_c = final.endpoint_deflected, final.rotation_deflected
    return compensation_result(
        method, q_t, target.endpoint_rigid, target.rotation_rigid, q_c, p_c, r_c, iterations,
        limited,
    )  # fmt: skip


def compensation_result(
    method: str,
    q_t: np.ndarray,
    p_t: np.ndarray,
    r_t: np.ndarray,
    q_c: np.ndarray,
    p_c: np.ndarray,
    r_c: np.ndarray,
    iterations: np.ndarray,
    limited: np.ndarray,
    errors: tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray] | None = None,
) -> BatchCompensation:
    """The commands ``q_c`` (n, nv) for targets ``q_t``, judged: residuals, unmet tasks.

    ``p_t``, ``r_t`` are the rigid target endpoint frames, ``p_c``, ``r_c`` the
    deflected ones at the commands; ``errors`` their
    :func:`~boomkit.kinematics.frame_errors` when the caller has them.
    """
    if errors is None:
        errors = frame_errors(p_t, r_t, p_c, r_c)
    _, position, _, orientation = errors
    unmet_position, unmet_orientation = unmet_tasks(method, position, orientation, q_t.shape[1])
    return BatchCompensation.trusted(
        residual=position,  # |p_t − p_c|: the bits of |p_c − p_t|
        method=method,
        q_target=q_t,
        q_command=q_c,
        endpoint_target=p_t,
        endpoint_compensated=p_c,
        orientation_residual=orientation,
        iterations=iterations,
        limited=limited,
        unmet_position=unmet_position,
        unmet_orientation=unmet_orientation,
    )


def unmet_tasks(
    method: str, position: np.ndarray | float, orientation: np.ndarray | float, nv: int
) -> tuple[np.ndarray | bool, np.ndarray | bool]:
    """Whether a command's position and orientation tasks are unmet: the one rule.

    ``exact`` only (the other methods set no task): the position beyond ten times
    :data:`POSITION_TOL`, the orientation beyond 1e-6 rad where it is a task. Arrays
    (n,) or one pose's floats alike.

    Args:
        method: the compensation method.
        position: |p_t − p_c| [m].
        orientation: the orientation residual [rad].
        nv: the joints.
    """
    exact = method == "exact"
    # With three joints or fewer the position takes them all: the orientation is no task
    # then, and cannot be "unmet".
    return (
        exact & (position > 10 * POSITION_TOL),
        exact & (orientation > 1e-6) & exact_orientation_task(nv),
    )


def compensate(
    boom: BoomLike,
    q: object,
    method: str = "exact",
    load: Load | None = None,
    frame: str | None = None,
    source: ShapeSource | None = None,
    allow_outside_limits: bool = False,
    theory: str = DEFAULT_THEORY,
    allow_large_deflection: bool = False,
) -> Compensation:
    """Joint values to command so that the deflected endpoint reaches the rigid target.

    Args:
        boom: the boom (:class:`boomkit.Boom`).
        q: target joint values [rad] ([m] for prismatic joints), (nv,).
        method: ``exact``, ``paper`` or ``none``.
        load: the load case.
        frame: the endpoint frame; the boom's default when ``None``.
        source: where the deflection comes from while computing the command
            (e.g. :class:`boomkit.sensors.SensorSource`); the beam model when ``None``.
            The result is always evaluated with the beam model.
        allow_outside_limits: accept a target outside the joint ranges.
        theory: ``linear`` or ``second-order``: the model the command is computed on
            and evaluated with.
        allow_large_deflection: compensate a deflection far beyond any boom instead of
            refusing it (:class:`~boomkit.ImplausibleDeflection`).

    Returns:
        The compensation, computed by the batch engine's code (one pose of it).

    Raises:
        ArgumentError: an argument of the wrong type (each named).
    """
    where = "boomkit.compensate"
    if not all(hasattr(boom, a) for a in ("boom_model", "check_q", "engine")):
        raise ArgumentError("boom", boom, "a boomkit.Boom (boomkit.load(path) makes one)", where)
    check_method(method)
    arguments.load_case(load, where)
    arguments.frame(frame, where)
    arguments.theory(theory, where)
    for key, value in (
        ("allow_outside_limits", allow_outside_limits),
        ("allow_large_deflection", allow_large_deflection),
    ):
        arguments.flag(value, key, where)
    if source is not None and not callable(getattr(source, "shapes", None)):
        raise ArgumentError(
            "source", source, "None or a shape source (e.g. boomkit.sensors.SensorSource)", where
        )
    q_t = boom.check_q(q, allow_outside_limits)
    engine = boom.engine(load, frame, theory=theory)
    # Its endpoints, refusals and plausibility are read, not its Euler ratios.
    target = engine.evaluate(q_t[None], skip_implausible=not allow_large_deflection, ratios=False)
    engine.drive.refuse(target)  # a cylinder at dead centre: one line naming it
    bad = target.implausible()
    if bad[0] and not allow_large_deflection:
        raise ImplausibleDeflection(
            float(target.deviation[0]),
            float(target.boom_length[0]),
            float(target.largest_rotation[0]),
        )
    result = compensate_batch(engine, q_t[None], method, source, target=target)
    names = boom.boom_model.joint_names
    unmet = [
        part
        for part, flag in (
            ("position", result.unmet_position[0]),
            ("orientation", result.unmet_orientation[0]),
        )
        if flag
    ]
    return Compensation(
        method=method,
        source="model" if source is None else "sensors",
        theory=engine.theory,
        joint_names=names,
        q_target=q_t,
        q_command=result.q_command[0],
        endpoint_target=result.endpoint_target[0],
        endpoint_compensated=result.endpoint_compensated[0],
        orientation_residual=float(result.orientation_residual[0]),
        iterations=int(result.iterations[0]),
        limited=tuple(n for n, hit in zip(names, result.limited[0], strict=True) if hit),
        unmet=tuple(unmet),
        orientation_task=exact_orientation_task(len(names)),
    )
