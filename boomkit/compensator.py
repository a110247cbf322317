"""Compensation in a control loop: one call a cycle, warm-started from the last answer.

A boom's endpoint controller asks, every cycle, which joint values to command so that
the bent boom's endpoint is where it should be. :meth:`boomkit.Boom.compensator`
answers for a desired joint vector (the rigid command: the deflected endpoint is to be
where the rigid endpoint of the desired joints is), :meth:`boomkit.Boom.target_compensator`
for a Cartesian target. Both are the solvers of :mod:`boomkit.compensation` and
:mod:`boomkit.targets` (:meth:`~boomkit.Boom.compensate`'s Newton iteration;
:meth:`~boomkit.Boom.reach`, then :meth:`~boomkit.Boom.path`'s next sample) started from
the previous cycle's answer, so that along a smooth trajectory a cycle takes one or two
Newton steps. Each call returns a :class:`ControlStep`; the object keeps only the last
one and the state its warm start needs (nothing grows with the number of calls).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from boomkit import _newton, _targets, arguments
from boomkit.compensation import (
    MAX_ITERATIONS,
    ORIENTATION_TOL,
    POSITION_TOL,
    _bounded_step,
    compensate_batch,
    exact_newton,
    exact_orientation_task,
    free_directions,
    unmet_tasks,
)
from boomkit.deflection import Engine
from boomkit.errors import ImplausibleDeflection
from boomkit.kinematics import frame_errors
from boomkit.model import Load
from boomkit.states import DEFAULT_THEORY, BatchState
from boomkit.targets import reach_batch, solve
from boomkit.theories import Evaluation

if TYPE_CHECKING:
    from boomkit.boom import Boom

__all__ = ["CONTROL_METHODS", "Compensator", "ControlStep", "TargetCompensator"]

#: The one pose a compensator's arrays hold, as row indices.
_ROW = np.zeros(1, dtype=np.int64)
#: The methods of :class:`Compensator`: Newton to the target, or the paper's one shot.
CONTROL_METHODS = ("exact", "paper")


@dataclass(frozen=True, slots=True)
class ControlStep:
    """One cycle's command and what it achieves.

    Attributes:
        q_command: the joint values to command [rad] ([m] for prismatic joints), (nv,).
        target: where the deflected endpoint is to be, base frame [m], (3,): the rigid
            endpoint of the desired joints, or the Cartesian target.
        endpoint: the deflected endpoint at ``q_command`` [m], (3,).
        residual: |endpoint − target| [m].
        steps: solver iterations this cycle took (Newton steps; 1 for ``paper``).
        converged: the solver met its tolerances (``exact``: the endpoint within
            0.1 µm and, with more than three joints, its orientation; a target: within
            10 nm and the pitch asked for). ``paper`` is one shot: always ``True``.
        limited: the joints held at a limit of their range by the command.
        orientation_residual: angle between the endpoint frame's rigid target
            orientation and the compensated one [rad]; NaN for a Cartesian target.
    """

    q_command: np.ndarray
    target: np.ndarray
    endpoint: np.ndarray
    residual: float
    steps: int
    converged: bool
    limited: tuple[str, ...]
    orientation_residual: float = math.nan

    @property
    def clamped(self) -> bool:
        """Whether a joint met its limit."""
        return bool(self.limited)

    def to_dict(self) -> dict[str, object]:
        """The JSON form, SI units."""
        return {
            "q_command": self.q_command.tolist(),
            "target": self.target.tolist(),
            "endpoint": self.endpoint.tolist(),
            "residual": self.residual,
            "steps": self.steps,
            "converged": self.converged,
            "clamped": self.clamped,
            "limited": list(self.limited),
            "orientation_residual": (
                None if math.isnan(self.orientation_residual) else self.orientation_residual
            ),
        }


class _Judged:
    """A compensator's buffers for judging its warm start (``judge`` in boomkit/_newton.c).

    One pose's: its errors, whether it is done, and the judge's memory of the nearest
    iterate, which a start alone does not need but the kernel writes. Reused call after
    call; nothing of them outlives the call.
    """

    def __init__(self, nv: int) -> None:
        self.free = np.ones((1, nv), dtype=bool)
        self.previous, self.best_err = np.empty(1), np.empty(1)
        self.best_q, self.best_p, self.best_r = (
            np.empty((1, nv)),
            np.empty((1, 3)),
            np.empty((1, 3, 3)),
        )
        self.e_p, self.err = np.empty((1, 3)), np.empty(1)
        self.e_o, self.norm_o = np.empty((1, 3)), np.empty(1)
        self.done = np.empty(1, dtype=bool)
        #: The steps of an answer that is its start.
        self.no_steps = np.zeros(1, dtype=np.int64)


def _refuse(engine: Engine, state: BatchState, allow_large_deflection: bool) -> None:
    """As :meth:`boomkit.Boom.compensate`: a cylinder at dead centre, a unit slip."""
    engine.drive.refuse(state)
    if not allow_large_deflection and state.implausible()[0]:
        raise ImplausibleDeflection(
            float(state.deviation[0]),
            float(state.boom_length[0]),
            float(state.largest_rotation[0]),
        )


class Compensator:
    """Desired joint values in, compensated joint command out, one call a control cycle.

    Made by :meth:`boomkit.Boom.compensator`. ``comp(q_desired)`` returns the
    :class:`ControlStep` whose command puts the deflected endpoint where the rigid
    endpoint of ``q_desired`` is, by :func:`boomkit.compensate`'s Newton iteration
    (``exact``) started from ``q_desired`` plus the correction extrapolated from the
    last three calls (through them, a parabola) instead of from ``q_desired``. Each
    call's correction is kept refined by one more Newton step from its answer, not
    evaluated (the answer met the tolerances, but carries errors up to them into the
    next start): along a smooth path at 1 kHz the start then meets the tolerances
    already (all but 2 and 3 of 9,999 warm calls on the bundled 24 m and 52 m booms,
    ``examples/control_loop.py``'s path). The first call
    (and the first after :meth:`reset`) starts from ``q_desired``, as compensate does:
    its very numbers.

    Where the task leaves joint motions free — a boom with more than three luffing
    joints: the position and the last link's pitch take three — the warm start's
    correction has no part in them (the free motions of the last command), so that the
    command is a function of ``q_desired`` and does not drift along them from cycle to
    cycle. Compensate's own choice there is an accident of its iterates (from
    ``q_desired``, to within about 1e-6 rad on the 36 m boom and 2e-4 rad on the 52 m
    one); ``warm=False`` gives it, in its number of steps. With a slew and three
    luffing joints (the 24 m boom) the answer is unique: compensate's, to 1e-9 rad.

    Args:
        boom: the boom.
        load: the load case; URDF masses when ``None``.
        frame: the endpoint frame; the boom's default when ``None``.
        theory: ``linear`` or ``second-order``.
        method: ``exact`` (Newton) or ``paper`` (the paper's one-shot correction).
        max_steps: the most Newton steps a cycle takes (``exact``); a cycle that runs
            out of them returns its last iterate, ``converged`` False.
        allow_outside_limits: accept desired joints outside their ranges.
        allow_large_deflection: as :meth:`boomkit.Boom.compensate`.
        warm: start each call from the last answer; ``False``: from ``q_desired``, as
            :func:`boomkit.compensate` does (its very numbers, in more steps).

    Attributes:
        last: the last cycle's step; ``None`` before the first and after :meth:`reset`.
    """

    def __init__(
        self,
        boom: Boom,
        load: Load | None = None,
        frame: str | None = None,
        theory: str = DEFAULT_THEORY,
        method: str = "exact",
        max_steps: int = MAX_ITERATIONS,
        allow_outside_limits: bool = False,
        allow_large_deflection: bool = False,
        warm: bool = True,
    ) -> None:
        where = "Boom.compensator"
        self.warm = arguments.flag(warm, "warm", where)
        arguments.load_case(load, where)
        arguments.frame(frame, where)
        arguments.theory(theory, where)
        self.method = arguments.choice(method, "method", CONTROL_METHODS, where)
        self.max_steps = arguments.count(max_steps, "max_steps", where)
        self.allow_outside_limits = arguments.flag(
            allow_outside_limits, "allow_outside_limits", where
        )
        self.allow_large_deflection = arguments.flag(
            allow_large_deflection, "allow_large_deflection", where
        )
        self._boom = boom
        # The engine boomkit.compensate takes: the same code, the same answer.
        self.engine = boom.engine(load, frame, theory=theory)
        self._names = boom.boom_model.joint_names
        self._lower, self._upper = self.engine.boom.lower, self.engine.boom.upper
        self._orientation = exact_orientation_task(len(self._names))
        self.last: ControlStep | None = None
        self.reset()

    def reset(self) -> None:
        """Forget the warm start: the next call starts from its desired joints."""
        # The last three corrections (command − desired, refined), (1, nv), how many of
        # them there are, and the last state.
        nv = len(self._names)
        self._dq = self._dq_before = self._dq_before2 = np.zeros((1, nv))
        self._history = 0
        # The motions the task leaves free at the last command (none: zeros), (1, nv, nv).
        self._free = np.zeros((1, nv, nv))
        self._state: BatchState | Evaluation | None = None
        self._limited = np.zeros(0, dtype=bool)
        # Whether the task leaves joint motions free (None: not known before an answer).
        self._redundant: bool | None = None
        self._judged = _Judged(nv)
        self.last = None

    def __call__(self, q_desired: object) -> ControlStep:
        """The command for desired joint values [rad] ([m] for prismatic joints), (nv,).

        Raises:
            PoseError: not one finite number per joint.
            JointLimitError: a desired value outside its range (unless allowed).
            ImplausibleDeflection: see ``allow_large_deflection``.
        """
        q_t = self._boom.check_q(q_desired, self.allow_outside_limits)[None]
        engine, large = self.engine, self.allow_large_deflection
        state: BatchState | Evaluation  # where Newton starts, evaluated
        if self.method == "paper" or self._state is None or not self.warm:
            # Cold, as boomkit.compensate: the target evaluated, Newton from it.
            # Its endpoints and refusals are read, not its Euler ratios (as compensate).
            target = engine.evaluate(q_t, skip_implausible=not large, ratios=False)
            _refuse(engine, target, large)
            if self.method == "paper":
                result = compensate_batch(engine, q_t, "paper", target=target)
                return self._keep(
                    result.q_command[0], result.endpoint_target[0],
                    result.endpoint_compensated[0], float(result.residual[0]),
                    float(result.orientation_residual[0]), int(result.iterations[0]),
                    result.limited[0],
                    bool(result.unmet_position[0] or result.unmet_orientation[0]), None,
                    result.dq,
                )  # fmt: skip
            p_t, r_t = target.endpoint_rigid, target.rotation_rigid
            q_0, state = q_t.copy(), target
        else:
            # Warm: the target needs only the rigid kinematics of q_desired, and Newton
            # starts from q_desired plus the correction extrapolated from the last two
            # (it changes slowly with q: along a smooth path the start is met already,
            # or after one step).
            p_t, r_t = rigid_frame(engine, q_t)
            # The parabola through the last three corrections at the next cycle (the
            # line through two, while there are only two).
            if self._history >= 3:
                predicted = 3 * self._dq - 3 * self._dq_before + self._dq_before2
            elif self._history == 2:
                predicted = 2 * self._dq - self._dq_before
            else:
                predicted = self._dq
            if self._redundant:
                # Where the joints leave motions free (more luffing joints than the task
                # takes), the correction has none of them: a function of q_desired,
                # which the Newton steps (in the task's row space) keep, not a history
                # that drifts.
                predicted = predicted - self._free[0] @ predicted[0]
            # Clipped to the ranges (np.clip's own argument handling costs more here).
            q_0 = np.minimum(np.maximum(q_t + predicted, self._lower), self._upper)
            # Its deflected chain is what Newton reads; a state of it only if it is the
            # answer (exact_newton makes it).
            state = engine.evaluation(q_0, skip_implausible=not large)
        limited = np.zeros(q_t.shape, dtype=bool)
        errors = None
        last: BatchState | Evaluation | None
        if isinstance(state, Evaluation):
            # The warm start judged as exact_newton judges its first iterate (the same
            # kernel, into this compensator's own buffers, nothing kept of them past
            # the call): where it meets the tolerances (as a rule, along a smooth path)
            # it is the answer, with those errors, and Newton is not entered.
            p_d, r_d, _ = engine.deflected_endpoint(state)
            j = self._judged
            j.previous.fill(np.inf)
            j.best_err.fill(np.inf)
            _newton.judge(
                np.ascontiguousarray(p_t), np.ascontiguousarray(r_t), np.ascontiguousarray(p_d),
                np.ascontiguousarray(r_d), _ROW, q_0, j.free, j.previous, j.best_err, j.best_q,
                j.best_p, j.best_r, POSITION_TOL, ORIENTATION_TOL, j.e_p, j.err, j.e_o,
                j.norm_o, j.done,
            )  # fmt: skip
            if j.done[0]:
                errors = (j.e_p, j.err, j.e_o, j.norm_o)
        if errors is not None:
            q_c, steps, p_c, r_c, last = q_0, j.no_steps, p_d, r_d, state
        else:
            # The answer as evaluated: only its deflected chain is read here, and a
            # state of it is made only to name why it is refused.
            q_c, steps, p_c, r_c, last = exact_newton(
                engine, p_t, r_t, q_0, state, None, np.ones(q_t.shape, dtype=bool), limited,
                self.max_steps, as_evaluation=True,
            )  # fmt: skip
        if last is None:
            last = engine.evaluation(q_c, skip_implausible=not large)
        # The answer's deflection is checked as compensate checks the target's.
        if isinstance(last, BatchState):
            _refuse(engine, last, large)
        elif engine.implausible(last)[0]:
            _refuse(engine, engine.batch_state(last, False), large)
        if self._limited.any():
            # A joint the last command held at its limit, still there, is still held.
            at = (q_c[0] <= self._lower) | (q_c[0] >= self._upper)
            limited[0] |= self._limited & at
        # The answer's errors, read by its result and by the refinement alike.
        if errors is None:
            errors = frame_errors(p_t, r_t, p_c, r_c)
        residual, orientation = float(errors[1][0]), float(errors[3][0])
        unmet = unmet_tasks("exact", residual, orientation, q_t.shape[1])
        p_d, _, oMi_d = (
            (last.endpoint_deflected, None, last.oMi_deflected)
            if isinstance(last, BatchState)
            else engine.deflected_endpoint(last)
        )
        jac = engine.chain_jacobian(p_d, oMi_d)
        correction = None
        if self.warm:
            # The correction the next start extrapolates from: the answer's, one more
            # Newton step on (not evaluated), within the ranges.
            every = np.ones(q_t.shape, dtype=bool)
            refined = _bounded_step(
                jac, errors[0], errors[2], q_c, None, every, np.zeros(q_t.shape, dtype=bool),
                self._lower, self._upper,
            )  # fmt: skip
            correction = refined - q_t
        if self._redundant is not False:
            # Whether the task leaves motions free is known from the first answer (a
            # slew and three luffing joints leave none); then they are followed.
            self._free = free_directions(jac)
            if self._redundant is None:
                self._redundant = bool(np.trace(self._free[0]) > 0.5)
        return self._keep(
            q_c[0], p_t[0], p_c[0], residual, orientation, int(steps[0]), limited[0],
            bool(unmet[0] or unmet[1]), last, correction if correction is not None else q_c - q_t,
        )  # fmt: skip

    def _keep(
        self,
        q_command: np.ndarray,
        target: np.ndarray,
        endpoint: np.ndarray,
        residual: float,
        orientation: float,
        steps: int,
        limited: np.ndarray,
        unmet: bool,
        state: BatchState | Evaluation | None,
        correction: np.ndarray,
    ) -> ControlStep:
        """One pose's step, kept as the warm start with its state.

        Args:
            q_command: the command [rad] ([m] for prismatic joints), (nv,).
            target: the target endpoint [m], (3,).
            endpoint: the deflected endpoint at the command [m], (3,).
            residual: |target − endpoint| [m].
            orientation: the orientation residual [rad].
            steps: the solver's steps.
            limited: the joints held at a limit, (nv,) bool.
            unmet: a task unmet (:func:`~boomkit.compensation.unmet_tasks`).
            state: the command evaluated (``None``: not kept).
            correction: what the next start extrapolates from, (1, nv).
        """
        met = not unmet
        if self.method == "exact":
            # Out of steps, the last iterate may still be within the tolerances.
            tight = residual < POSITION_TOL and (
                orientation < ORIENTATION_TOL or not self._orientation
            )
            met = met and (steps < self.max_steps or tight)
        step = ControlStep(
            q_command=q_command,
            target=target,
            endpoint=endpoint,
            residual=residual,
            steps=steps,
            converged=bool(met),
            limited=tuple(n for n, hit in zip(self._names, limited.tolist(), strict=True) if hit)
            if limited.any()
            else (),
            orientation_residual=orientation,
        )
        dq = correction
        if self._state is None:  # no history: this correction alone
            self._history = 0
        self._dq_before2, self._dq_before = self._dq_before, self._dq
        self._history = min(self._history + 1, 3)
        self._dq, self._state, self._limited = dq, state, limited
        self.last = step
        return step


def rigid_frame(engine: Engine, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The rigid endpoint frame at ``q`` (n, nv): positions (n, 3) [m], rotations (n, 3, 3).

    The rigid kinematics alone, composed as :meth:`~boomkit.deflection.Engine.compose`
    places the rigid frame (``oMi[parent] · placement``, one kernel call: the same
    bits), without the statics and deflection.
    """
    _, oMi = engine.kinematics.placements(q)
    oMf = np.empty((q.shape[0], 1, 4, 4))
    frame = engine.frame_id
    _targets.frame(oMi, int(engine.frame_joints[frame]), engine.frame_placements[frame], oMf)
    return oMf[:, 0, :3, 3], oMf[:, 0, :3, :3]


class TargetCompensator:
    """Cartesian target in, joint command out, one target a control cycle.

    Made by :meth:`boomkit.Boom.target_compensator`. The first call (or the first
    after :meth:`reset`) is :meth:`boomkit.Boom.reach`'s solution (from ``q_from`` and
    poses spread over the ranges); every later one is :meth:`boomkit.Boom.path`'s next
    sample: :func:`boomkit.targets.solve` from the previous command and nearest to it,
    so the commands stay on one branch. A target that cannot be met is no exception:
    the step says so (``converged`` False) and commands the nearest pose found.

    Args:
        boom: the boom.
        load: the load case; URDF masses when ``None``.
        frame: the endpoint frame; the boom's default when ``None``.
        theory: ``linear`` or ``second-order``.
        weights: the redundancy rule's weights wᵢ > 0 per joint; 1/rangeᵢ² when ``None``.
        q_from: the first call's reference pose [rad]; the middle of the ranges when ``None``.
        allow_large_deflection: as :meth:`boomkit.Boom.reach` (checked at ``q_from``).

    Attributes:
        last: the last cycle's step; ``None`` before the first and after :meth:`reset`.
    """

    def __init__(
        self,
        boom: Boom,
        load: Load | None = None,
        frame: str | None = None,
        theory: str = DEFAULT_THEORY,
        weights: object = None,
        q_from: object = None,
        allow_large_deflection: bool = False,
    ) -> None:
        where = "Boom.target_compensator"
        boom._check_case(where, load, frame, theory)
        arguments.flag(allow_large_deflection, "allow_large_deflection", where)
        boom._check_movable(frame)
        self._boom = boom
        self.q_from = boom.mid_range_pose() if q_from is None else boom.check_q(q_from)
        self.weights = boom._check_weights(weights)
        # The backend of Boom.reach and Boom.path, so that the answers are theirs.
        self.engine = boom.engine(load, frame, theory=theory)
        _refuse(self.engine, self.engine.evaluate(self.q_from[None]), allow_large_deflection)
        self._names = boom.joint_names
        self._q: np.ndarray | None = None
        self.last: ControlStep | None = None

    def reset(self) -> None:
        """Forget the previous command: the next call solves as :meth:`boomkit.Boom.reach`."""
        self._q = None
        self.last = None

    def __call__(self, target: object, pitch: float | None = None) -> ControlStep:
        """The command whose deflected endpoint is on ``target`` [m], (3,).

        Args:
            target: the endpoint target, base frame [m], (3,).
            pitch: the last link's inclination above the horizontal [rad], or none.

        Raises:
            PoseError: not three finite coordinates, or a pitch beyond ±90°.
        """
        points, pitches = self._boom._check_target(target, pitch, None)
        if points.shape[0] != 1:
            raise arguments.ArgumentError(
                "target", target, "one point x, y, z [m] a call", "TargetCompensator"
            )
        engine = self.engine
        if self._q is None:
            sol, _ = reach_batch(engine, points, pitches, self.q_from, self.weights)
        else:
            previous = self._q[None]
            sol = solve(engine, points, previous, previous, pitches, True, self.weights)
        q_c = sol.q[0]
        step = ControlStep(
            q_command=q_c,
            target=points[0],
            endpoint=sol.endpoint[0],
            residual=float(sol.position_error[0]),
            steps=int(sol.iterations[0]),
            converged=bool(sol.met[0]),
            limited=tuple(n for n, hit in zip(self._names, sol.at_limit[0], strict=True) if hit),
        )
        self._q = q_c
        self.last = step
        return step
