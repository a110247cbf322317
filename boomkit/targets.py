"""From an endpoint target to joint commands: reach a point, follow a path, on the bent boom.

:func:`reach_batch` finds joint values whose *deflected* endpoint is on a Cartesian
target (and, optionally, whose last link has a given inclination, the ``pitch``: how
the end hose hangs), within the joint ranges. The same solver with the deflection
switched off is the rigid inverse kinematics that a controller ignoring the bending
would use; its miss, the deflected endpoint at the rigid answer, is reported beside.

The solver (:func:`solve`) works in two phases. First a Levenberg–Marquardt fit of the
task — the endpoint position and, with a pitch, the last link's inclination times the
boom's length, so that both are metres — plus η² times the weighted distance to a
reference pose, ‖q − q_from‖²_W with W = diag(wᵢ), wᵢ = 1/rangeᵢ² by default (each
joint's motion counted as a fraction of its range). Its minimum is, to O(η²), the pose
nearest to ``q_from`` among those that meet the task — the stated rule for the joints
the task leaves free — or, where none can, the pose whose endpoint comes nearest the
target. Then Newton steps of least W-norm on the task alone remove what the weighting
left in it. The Jacobian is the deflected chain's frame Jacobian with the section
transforms held fixed (as in :mod:`boomkit.compensation`), the deflection re-evaluated
at every iterate; the stationary point is therefore the rule's to the accuracy of that
Jacobian (≈ deviation / length, a second-order excess in distance). The solver is
local; :func:`reach_batch` starts from ``q_from`` and from poses spread over the ranges.

A joint at its limit whose step points outward is held there for that step (an active
set re-decided at every iterate), so a solution can lie on a limit.

Everything works on n targets at once through :class:`~boomkit.deflection.Engine`. The
iterations are compiled (``boomkit/_targets.c``): one kernel call an iteration besides
the evaluation of the iterates' endpoint chain (the rigid kinematics alone for the rigid
boom), target by target, so that a target's digits never depend on its batch. A solve
keeps the chain of its answers, so that the next one starting from them (a path's next
sample, a control loop's next cycle) does not evaluate it again.
"""

from __future__ import annotations

import csv
import io
import math
import pathlib
import re
import warnings
import weakref
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from boomkit import _targets
from boomkit.deflection import Engine
from boomkit.errors import BoomkitError, FileError
from boomkit.files import read_table, table_numbers
from boomkit.kernels import checked
from boomkit.loads import Load, file_load_columns, study_columns
from boomkit.states import _trusted, check_shapes

checked("_targets")  # built, and from this source

__all__ = [
    "ORIGIN_COLUMNS",
    "POSITION_TOL",
    "Reach",
    "Solution",
    "Tally",
    "Trajectory",
    "count_samples",
    "default_weights",
    "follow",
    "mid_range",
    "pitch_axis",
    "path_csv",
    "pitches",
    "reach_batch",
    "read_trajectory",
    "read_waypoints",
    "sample_polyline",
    "solve",
    "stack",
    "start_poses",
]

#: The task is met when the endpoint is this close to the target [m] …
POSITION_TOL = 1e-8
#: … and the last link's inclination this close to the pitch asked for [rad].
PITCH_TOL = 1e-9
#: Stationary when no joint moves more than this in a step [rad].
STEP_TOL = 1e-9
MAX_ITERATIONS = 40
#: Largest change of any joint in one step [rad]: a trust region for the linearisation.
MAX_STEP = 0.5
#: Weight of the distance to q_from against the task error (over the boom's length) in
#: the least-squares phase: small enough that it leaves the task unmet by about η² × the
#: boom's length (the second phase removes that), large enough to keep the system
#: conditioned (1/η²).
ETA2 = 1e-6
#: Levenberg–Marquardt damping (Marquardt's, relative to the diagonal): least, first,
#: and the most before a target counts as stationary.
DAMPING_MIN = 1e-12
DAMPING_START = 1e-9
DAMPING_MAX = 1e8
#: The damping's factor after a step that made the merit worse, its divisor after a better one.
DAMPING_UP = 10.0
DAMPING_DOWN = 3.0
#: A joint this close to a limit is on it [rad] ([m] for prismatic joints).
AT_LIMIT = 1e-12
#: The task-only second phase starts below this error [m] and takes at most this many steps.
POLISH_FROM = 1e-2
POLISH_ITERATIONS = 30
#: Starting poses spread over the ranges that :func:`reach_batch` tries besides q_from …
STARTS = 32
#: … and how many of the best rigid answers the bent boom starts from.
BENT_STARTS = 4
#: Out of reach, the nearest point is sought this many iterations further (see _nearest).
NEAREST_ITERATIONS = 200


def mid_range(lower: np.ndarray, upper: np.ndarray) -> np.ndarray:
    """The middle of each joint's range, 0 for a joint without limits, (nv,)."""
    mid = (lower + upper) / 2
    return np.where(np.isfinite(mid), mid, np.clip(0.0, lower, upper))


def default_weights(lower: np.ndarray, upper: np.ndarray) -> np.ndarray:
    """1/range² per joint (2π counted as the range of a joint without limits), (nv,)."""
    span = upper - lower
    span = np.where(np.isfinite(span) & (span > 0), span, 2 * math.pi)
    return 1.0 / span**2


def pitch_axis(engine: Engine) -> np.ndarray:
    """The last link's direction in the endpoint frame's axes, (3,).

    The last link is the one that carries the endpoint frame: its beam axis when it is
    flexible, else the direction from its joint to the frame.

    Raises:
        BoomkitError: the frame sits on its joint's origin and its link is not flexible,
            so no direction defines a pitch.
    """
    model = engine.model
    frame = model.frames[engine.frame_id]
    joint = frame.parentJoint
    rot = frame.placement.rotation
    for t in engine.tables:
        if t.link.joint_id == joint:
            return np.asarray(rot.T @ t.link.axis)
    chord = np.asarray(frame.placement.translation, dtype=float)
    if np.linalg.norm(chord) < 1e-9:
        raise BoomkitError(
            f"frame '{frame.name}' sits on its joint's axis and its link is not flexible: "
            "no direction of the last link defines a pitch; leave out the pitch"
        )
    return np.asarray(rot.T @ (chord / np.linalg.norm(chord)))


def _pitch_axis_or_none(engine: Engine) -> np.ndarray | None:
    """:func:`pitch_axis`, or ``None`` where no direction defines a pitch."""
    try:
        return pitch_axis(engine)
    except BoomkitError:
        return None


def _up(engine: Engine) -> np.ndarray:
    gravity = engine.case.gravity
    return -gravity / np.linalg.norm(gravity)


def pitches(engine: Engine, rotation: np.ndarray) -> np.ndarray:
    """Inclination of the last link above the horizontal [rad], (n,), from frame rotations."""
    d = rotation @ pitch_axis(engine)
    return np.arcsin(np.clip(d @ _up(engine), -1.0, 1.0))


@dataclass(frozen=True)
class Solution:
    """Joint values found for n targets.

    Attributes:
        q: joint values [rad] ([m] for prismatic joints), (n, nv).
        endpoint: the endpoint at ``q`` (deflected or rigid, as solved) [m], (n, 3).
        pitch: the last link's inclination at ``q`` [rad], (n,).
        position_error: |target − endpoint| [m], (n,).
        pitch_error: |pitch asked − pitch| [rad], (n,) (0 without a pitch task).
        met: whether the task is met (position within :data:`POSITION_TOL`, pitch within
            :data:`PITCH_TOL`), (n,).
        iterations: iterations taken, (n,).
        at_limit: joints on a limit at the end, (n, nv).
    """

    q: np.ndarray
    endpoint: np.ndarray
    pitch: np.ndarray
    position_error: np.ndarray
    pitch_error: np.ndarray
    met: np.ndarray
    iterations: np.ndarray
    at_limit: np.ndarray

    def __post_init__(self) -> None:
        n, nv = np.shape(self.q)
        check_shapes(
            self,
            {
                "endpoint": (n, 3),
                "pitch": (n,),
                "position_error": (n,),
                "pitch_error": (n,),
                "met": (n,),
                "iterations": (n,),
                "at_limit": (n, nv),
            },
        )

    @classmethod
    def trusted(cls, **fields: object) -> Solution:
        """A solution of the solver's own arrays, every field given: unchecked."""
        return _trusted(cls, fields)  # type: ignore[return-value]

    def select(self, keep: np.ndarray | slice | list[int]) -> Solution:
        """The targets ``keep`` (indices or a mask)."""
        return Solution.trusted(**{name: getattr(self, name)[keep] for name in _FIELDS})


#: The fields of a :class:`Solution`, in order.
_FIELDS = tuple(Solution.__dataclass_fields__)

#: The solver's constants as the kernels read them (boomkit/_targets.c's settings).
_SETTINGS = np.array(
    [
        ETA2,
        DAMPING_MIN,
        DAMPING_MAX,
        DAMPING_UP,
        DAMPING_DOWN,
        MAX_STEP,
        STEP_TOL,
        AT_LIMIT,
        POSITION_TOL,
        PITCH_TOL,
    ]
)


#: What the kernels read of the iterates' chains: the frames (k, f, 4, 4), the endpoint's
#: index among them, the frame Jacobians (k, 6, nv).
_Chain = tuple[np.ndarray, int, np.ndarray]


class _Chains:
    """The endpoint frames and frame Jacobians of a solver's iterates, rigid or deflected.

    The solver reads only the endpoint's chain: a deflected row its deflected frame and
    joint placements (:meth:`~boomkit.deflection.Engine.evaluation`, not made a
    :class:`~boomkit.states.BatchState`), a rigid row the rigid ones, for which the rigid
    kinematics alone is evaluated when no row of the batch is deflected. The Jacobian holds the
    section transforms fixed (:meth:`~boomkit.deflection.Engine.chain_jacobian`).

    Made once per engine (:func:`_chains`), with what the kernels read of it: the boom's
    length, the pitch axis (``None`` where no direction defines one), the unit vector
    against gravity and the joint ranges; and the chain of the last solve's answers
    (:meth:`keep`, :meth:`kept`).
    """

    def __init__(self, engine: Engine) -> None:
        self.engine = engine
        self.joint = int(engine.frame_joints[engine.frame_id])
        self.placement = np.ascontiguousarray(engine.frame_placements[engine.frame_id])
        self.length = _length(engine)
        axis = _pitch_axis_or_none(engine)
        self.axis = None if axis is None else np.ascontiguousarray(axis, dtype=float)
        self.up = np.ascontiguousarray(_up(engine), dtype=float)
        self.lower = np.ascontiguousarray(engine.boom.lower, dtype=float)
        self.upper = np.ascontiguousarray(engine.boom.upper, dtype=float)
        self.weights = default_weights(self.lower, self.upper)
        #: The last solve's answers (their bytes and which are bent) and their chain.
        self._last: tuple[tuple[bytes, bytes | bool], _Chain] | None = None

    def at(self, q: np.ndarray, bent: np.ndarray | bool) -> _Chain:
        """The frames (k, f, 4, 4), the endpoint's index among them, the Jacobians (k, 6, nv).

        Args:
            q: the iterates, (k, nv), C-contiguous.
            bent: which of them are on the deflected boom, (k,), or whether all are.
        """
        engine = self.engine
        mask = None
        if not isinstance(bent, bool):
            count = int(np.count_nonzero(bent))
            mask = bent if 0 < count < bent.size else None
            bent = count > 0
        if not bent:
            _, oMi = engine.kinematics.placements(q)
            placements = np.ascontiguousarray(oMi)
            frames = np.empty((q.shape[0], 1, 4, 4))
            _targets.frame(placements, self.joint, self.placement, frames)
        else:
            ev = engine.evaluation(q, check_buckling=False)
            _, placements, oMf_r, frames = ev.chain
            if mask is not None:
                # Each row's own chain, deflected or rigid (its endpoint frame alone).
                end = engine.frame_id if frames.shape[1] > 1 else 0
                oMf_d, frames = frames, np.empty((q.shape[0], 1, 4, 4))
                oD, placements = placements, np.empty(placements.shape)
                oMi = np.ascontiguousarray(ev.oMi)
                _targets.pick(mask, oMf_d, oMf_r, end, oD, oMi, frames, placements)
        end = engine.frame_id if frames.shape[1] > 1 else 0
        return frames, end, engine.chain_jacobian(frames[:, end, :3, 3], placements)

    def keep(self, q: np.ndarray, bent: np.ndarray | bool, chain: _Chain) -> None:
        """Keep the chain of a solve's answers ``q`` (k, nv) for the next solve (:meth:`kept`).

        One solve's, replaced by the next (a few kB that do not grow).
        """
        self._last = (self._key(q, bent), chain)

    def kept(self, q: np.ndarray, bent: np.ndarray | bool) -> _Chain | None:
        """The chain :meth:`at` would give, where the last solve ended at exactly ``q``.

        A solve that starts where the last one ended (the next sample of a path, the
        next cycle of a control loop) finds its first iterates' chain already evaluated,
        the same bits (with the same flags); ``None`` anywhere else.
        """
        last = self._last
        return last[1] if last is not None and last[0] == self._key(q, bent) else None

    @staticmethod
    def _key(q: np.ndarray, bent: np.ndarray | bool) -> tuple[bytes, bytes | bool]:
        return q.tobytes(), bent if isinstance(bent, bool) else bent.tobytes()


#: Each engine's :class:`_Chains`, made at its first solve.
_CHAINS: weakref.WeakKeyDictionary[Engine, _Chains] = weakref.WeakKeyDictionary()


def _chains(engine: Engine) -> _Chains:
    chains = _CHAINS.get(engine)
    if chains is None:
        chains = _CHAINS[engine] = _Chains(engine)
    return chains


class Tally:
    """Solver rows done out of those planned, told to ``progress(done, planned)``.

    A row is one target from one start; it is done when its least-squares phase ends
    (the short polishing phase after it is not counted). Reported once per iteration of
    the whole batch, not per row.
    """

    def __init__(self, progress: Callable[[int, int], None]) -> None:
        self.progress = progress
        self.done = 0
        self.planned = 0

    def plan(self, rows: int) -> None:
        """``rows`` more rows to solve."""
        self.planned += rows
        self.progress(self.done, self.planned)

    def finish(self, rows: int) -> None:
        """``rows`` rows done."""
        if rows:
            self.done += rows
            self.progress(self.done, self.planned)


def solve(
    engine: Engine,
    position: np.ndarray,
    q_start: np.ndarray,
    q_from: np.ndarray,
    pitch: np.ndarray | None = None,
    deflected: bool | np.ndarray = True,
    weights: np.ndarray | None = None,
    max_iterations: int = MAX_ITERATIONS,
    tally: Tally | None = None,
) -> Solution:
    """Joint values whose endpoint is on ``position``, nearest to ``q_from``, for n targets.

    Two phases. First a Levenberg–Marquardt least-squares fit of the task and, weighted
    by η² (:data:`ETA2`), the distance to ``q_from``: its minimum is, to O(η²), the pose
    nearest to ``q_from`` among those that meet the task, or the pose whose endpoint is
    nearest the target when none can. Then Newton steps of least W-norm on the task
    alone remove the O(η²) the weighting left in it.

    Args:
        engine: the boom under its load case (and theory).
        position: endpoint targets, base frame [m], (n, 3).
        q_start: where each iteration starts [rad], (n, nv) (clipped to the ranges).
        q_from: the reference pose of the redundancy rule, (n, nv) or (nv,).
        pitch: the last link's inclination asked for [rad], (n,), or no pitch task.
        deflected: solve on the deflected boom (``True``) or the rigid one, per target
            (n,) or for all.
        weights: the joint weights wᵢ of the rule; :func:`default_weights` when ``None``.
        max_iterations: most iterations per target and phase.
        tally: told of the rows as their first phase ends (a progress bar).

    Returns:
        The solution, whether or not the task could be met (see ``met``): where it
        cannot, the endpoint found is the nearest reachable point from these starts.
        Its poses are not probed for buckling (``check_buckling``): the caller
        evaluates the answer it keeps.
    """
    chains = _chains(engine)
    lower, upper, length, axis, up = (
        chains.lower,
        chains.upper,
        chains.length,
        chains.axis,
        chains.up,
    )
    position = np.ascontiguousarray(position, dtype=float)
    n, nv = position.shape[0], engine.nv
    # The same for every row (the batch's common case): no per-row selection.
    bent: np.ndarray | bool
    if isinstance(deflected, (bool, np.bool_)):
        bent = bool(deflected)
    else:
        flags = np.asarray(deflected, dtype=bool)
        if flags.shape != (n,):
            flags = np.broadcast_to(flags, (n,))
        count = int(np.count_nonzero(flags))
        bent = flags.copy() if 0 < count < n else count > 0
    w = chains.weights if weights is None else np.ascontiguousarray(weights, dtype=float)
    q = np.ascontiguousarray(np.minimum(np.maximum(np.asarray(q_start, dtype=float), lower), upper))
    q_ref = np.asarray(q_from, dtype=float)
    if q_ref.shape != (n, nv):
        q_ref = np.broadcast_to(q_ref, (n, nv))
    q_ref = np.ascontiguousarray(q_ref)
    aim = None if pitch is None else np.ascontiguousarray(pitch, dtype=float)
    if pitch is not None and axis is None:
        pitch_axis(engine)  # raises: no direction of the last link defines a pitch

    def chain(rows: np.ndarray) -> _Chain:
        # The rows are always in order (the kernels keep it), so n of them are all.
        if rows.size == n:
            return chains.at(q, bent)
        return chains.at(q[rows], bent if isinstance(bent, bool) else bent[rows])

    # Phase 1: Levenberg–Marquardt with a merit of task error and distance, one kernel
    # call an iteration (boomkit/_targets.c's lm_iteration) besides the evaluation. It
    # leaves the task at each row's last evaluated pose, and whether that is its answer.
    m = 3 if pitch is None else 4
    e, a = np.empty((n, m)), np.empty((n, m, nv))
    endpoint, now_pitch = np.empty((n, 3)), np.empty(n)
    # Each row's chain at its last evaluated pose: at the end, that of its answer.
    kept_frame, kept_jac = np.empty((n, 1, 4, 4)), np.empty((n, 6, nv))
    final = np.zeros(n, dtype=bool)
    iterations = np.zeros(n, dtype=np.int64)
    damping, merit = np.empty(n), np.empty(n)
    damping.fill(DAMPING_START)
    merit.fill(np.inf)
    q_prev = q.copy()
    every = np.arange(n, dtype=np.int64)
    active = every
    known = chains.kept(q, bent)  # the first iterates are where the last solve ended
    for _ in range(max_iterations):
        if not active.size:
            break
        if known is None:
            frames, end, jac = chain(active)
        else:
            (frames, end, jac), known = known, None
        following = np.empty(active.size, dtype=np.int64)
        count = _targets.lm_iteration(
            frames, end, jac, active, position, aim, length, axis, up, q, q_prev, q_ref, w,
            damping, merit, iterations, lower, upper, _SETTINGS, following, e, a, endpoint,
            now_pitch, final, kept_frame, kept_jac,
        )  # fmt: skip
        if tally is not None:
            tally.finish(active.size - count)
        active = following[:count]
    if tally is not None:
        tally.finish(active.size)  # those the iterations ran out on
    # Phase 2: the task alone, steps of least W-norm (from where phase 1 came close),
    # after evaluating the rows whose answer phase 1 did not evaluate (undone or cut off).
    if not final.all():
        stale = np.flatnonzero(~final)
        frames, end, jac = chain(stale)
        _targets.task(
            frames, end, jac, stale, position, aim, length, axis, up, e, a, endpoint, now_pitch,
            kept_frame, kept_jac,
        )  # fmt: skip
    # The rows polished: those phase 1 left within POLISH_FROM of their task, then those
    # that stepped.
    active, near = every, POLISH_FROM
    for _ in range(POLISH_ITERATIONS):
        following = np.empty(active.size, dtype=np.int64)
        count = _targets.polish(
            e, a, active, q, w, lower, upper, iterations, length, _SETTINGS, near, following
        )
        active, near = following[:count], math.inf
        if not count:
            break
        frames, end, jac = chain(active)
        _targets.task(
            frames, end, jac, active, position, aim, length, axis, up, e, a, endpoint, now_pitch,
            kept_frame, kept_jac,
        )  # fmt: skip
    position_error, pitch_error, met = np.empty(n), np.empty(n), np.empty(n, dtype=bool)
    at_limit = np.empty((n, nv), dtype=bool)
    _targets.errors(
        e, q, lower, upper, length, _SETTINGS, position_error, pitch_error, met, at_limit
    )
    if n:
        chains.keep(q, bent, (kept_frame, 0, kept_jac))
    return Solution.trusted(
        q=q,
        endpoint=endpoint,
        pitch=now_pitch,
        position_error=position_error,
        pitch_error=pitch_error,
        met=met,
        iterations=iterations,
        at_limit=at_limit,
    )


def start_poses(lower: np.ndarray, upper: np.ndarray, count: int) -> np.ndarray:
    """``count`` starting poses spread over the joint ranges, the same every time, (count, nv).

    A fixed-seed quasi-random set: the answer for a target does not depend on the run.
    """
    lo = np.where(np.isfinite(lower), lower, -math.pi)
    hi = np.where(np.isfinite(upper), upper, math.pi)
    rng = np.random.default_rng(20201)
    return lo + rng.random((count, lower.size)) * (hi - lo)


def _best(
    engine: Engine,
    position: np.ndarray,
    pitch: np.ndarray | None,
    ref: np.ndarray,
    w: np.ndarray,
    begin: np.ndarray,
    deflected: bool,
    tally: Tally | None = None,
) -> tuple[Solution, Solution]:
    """Each of n targets solved from s starts (n, s, nv): the kept answers, and all."""
    n, s, nv = begin.shape
    sol = solve(
        engine,
        np.repeat(position, s, axis=0),
        begin.reshape(-1, nv),
        np.repeat(ref, s, axis=0),
        None if pitch is None else np.repeat(pitch, s),
        deflected,
        w,
        tally=tally,
    )
    distance, miss, met = _scores(engine, sol, ref, w, s)
    score = np.where(met, distance, np.inf)
    best = np.where(met.any(axis=1), score.argmin(axis=1), miss.argmin(axis=1))
    return sol.select(np.arange(n) * s + best), sol


def _scores(
    engine: Engine, sol: Solution, ref: np.ndarray, w: np.ndarray, s: int
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """By target and start (n, s): the rule's distance, the miss [m], whether the task is met."""
    n = ref.shape[0]
    distance = (((sol.q - np.repeat(ref, s, axis=0)) ** 2) * w).sum(axis=1).reshape(n, s)
    miss = (sol.position_error + sol.pitch_error * _length(engine)).reshape(n, s)
    return distance, miss, sol.met.reshape(n, s)


def reach_batch(
    engine: Engine,
    position: np.ndarray,
    pitch: np.ndarray | None = None,
    q_from: np.ndarray | None = None,
    weights: np.ndarray | None = None,
    starts: int = STARTS,
    progress: Callable[[int, int], None] | None = None,
) -> tuple[Solution, Solution]:
    """Joint values for n targets on the deflected boom, and the rigid boom's, by the rule.

    Every target is solved on the rigid boom from ``q_from`` and from ``starts`` poses
    spread over the ranges (:func:`start_poses`), then on the deflected boom from each
    of those rigid answers. Of the answers that meet the task, the one nearest to
    ``q_from`` in the W-norm is kept; when none does, the one whose endpoint comes
    nearest the target.

    Args:
        engine: the boom under its load case.
        position: targets [m], (n, 3).
        pitch: the last link's inclinations asked for [rad], (n,), or none.
        q_from: reference poses (n, nv) or (nv,); :func:`mid_range` when ``None``.
        weights: the rule's joint weights; :func:`default_weights` when ``None``.
        starts: starting poses besides ``q_from``.
        progress: ``progress(done, planned)``, counted in solver rows (a target from
            one start), once per iteration; ``planned`` grows when targets out of reach
            are searched further.

    Returns:
        The deflected boom's solutions and the rigid boom's (its inverse kinematics).
    """
    boom = engine.boom
    lower, upper = boom.lower, boom.upper
    position = np.asarray(position, dtype=float).reshape(-1, 3)
    n, nv = position.shape[0], engine.nv
    ref = mid_range(lower, upper) if q_from is None else np.asarray(q_from, dtype=float)
    ref = np.broadcast_to(ref, (n, nv))
    w = default_weights(lower, upper) if weights is None else np.asarray(weights, dtype=float)
    spread = np.broadcast_to(start_poses(lower, upper, starts), (n, starts, nv))
    begin = np.concatenate([ref[:, None], spread], axis=1)
    pitch = None if pitch is None else np.asarray(pitch, dtype=float).reshape(n)
    tally = None if progress is None else Tally(progress)
    if tally is not None:
        tally.plan(n * begin.shape[1] + n * min(BENT_STARTS, begin.shape[1]))
    rigid, every = _best(engine, position, pitch, ref, w, begin, False, tally)
    # The bent boom's answers lie next to the rigid ones on the same branch: it starts
    # from the few best rigid answers by the rule (those that meet the task, nearest
    # q_from first; else those that come nearest), not from every start again.
    s = begin.shape[1]
    distance, miss, met = _scores(engine, every, ref, w, s)
    # Met first, nearest q_from among them; then the rest, nearest the target first.
    order = np.lexsort((np.where(met, distance, miss), ~met), axis=1)[:, :BENT_STARTS]
    chosen = every.q.reshape(n, s, nv)[np.arange(n)[:, None], order]
    bent, _ = _best(engine, position, pitch, ref, w, chosen, True, tally)
    return _nearest(engine, position, pitch, w, bent, tally), rigid


def _nearest(
    engine: Engine,
    position: np.ndarray,
    pitch: np.ndarray | None,
    w: np.ndarray | None,
    sol: Solution,
    tally: Tally | None = None,
) -> Solution:
    """``sol`` with its answers for targets out of reach moved to the nearest point.

    Out of reach, the least-squares phase creeps: the pull towards ``q_from`` and a
    merit that is flat along the workspace's edge leave it, after its iterations, a few
    centimetres from the nearest point (off the target's slew plane, say). It goes on
    from where it stopped, for :data:`NEAREST_ITERATIONS`, with the distance counted
    from its own answer (so nothing pulls it back), and keeps what comes nearer.
    """
    out = np.flatnonzero(~sol.met)
    if not out.size:
        return sol
    if tally is not None:
        tally.plan(out.size)
    more = solve(
        engine, position[out], sol.q[out], sol.q[out],
        None if pitch is None else pitch[out], True, w, NEAREST_ITERATIONS, tally,
    )  # fmt: skip
    length = _length(engine)
    before = sol.position_error[out] + sol.pitch_error[out] * length
    after = more.position_error + more.pitch_error * length
    better = out[after < before]
    if not better.size:
        return sol
    fields = {name: getattr(sol, name).copy() for name in Solution.__dataclass_fields__}
    picked = more.select(after < before)
    for name in fields:
        fields[name][better] = getattr(picked, name)
        if name == "iterations":
            fields[name][better] += sol.iterations[better]
    return Solution(**fields)


def _length(engine: Engine) -> float:
    """The boom's flexible spans added up [m] (1 m without any): the pitch's lever."""
    return float(sum(t.link.length for t in engine.tables)) or 1.0


def count_samples(points: np.ndarray, step: float) -> float:
    """How many samples :func:`sample_polyline` makes, before making any.

    The waypoints included: every segment is one part at least. A float, so that a step
    too small for any count says ``inf`` rather than overflowing.
    """
    lengths = np.linalg.norm(np.diff(np.asarray(points, dtype=float), axis=0), axis=1)
    with np.errstate(over="ignore", divide="ignore", invalid="ignore"):
        parts = np.maximum(1.0, np.ceil(lengths / step - 1e-9))
    return float(1.0 + parts.sum())


def sample_polyline(
    points: np.ndarray, step: float, pitch: np.ndarray | None = None
) -> tuple[np.ndarray, np.ndarray, np.ndarray | None]:
    """Samples every ``step`` along a polyline, its vertices kept.

    Each segment is cut into ⌈length/step⌉ equal parts, so no sample is further than
    ``step`` from the next and every waypoint is a sample.

    Args:
        points: the waypoints [m], (m, 3), m ≥ 2 (or 1: one sample).
        step: the largest distance between samples [m], > 0.
        pitch: a pitch per waypoint [rad], (m,), interpolated along each segment.

    Returns:
        Arc length of each sample [m] (k,), the samples [m] (k, 3), their pitch (k,) or None.
    """
    points = np.asarray(points, dtype=float)
    s_out, p_out, a_out = [np.zeros(1)], [points[:1]], [None if pitch is None else pitch[:1]]
    done = 0.0
    for i in range(points.shape[0] - 1):
        seg = points[i + 1] - points[i]
        length = float(np.linalg.norm(seg))
        parts = max(1, math.ceil(length / step - 1e-9))
        t = np.arange(1, parts + 1) / parts
        s_out.append(done + t * length)
        p_out.append(points[i] + t[:, None] * seg)
        if pitch is not None:
            a_out.append(pitch[i] + t * (pitch[i + 1] - pitch[i]))
        done += length
    return (
        np.concatenate(s_out),
        np.concatenate(p_out),
        None if pitch is None else np.concatenate(a_out),  # type: ignore[arg-type]
    )


def follow(
    engine: Engine,
    position: np.ndarray,
    pitch: np.ndarray | None,
    q_from: np.ndarray | None,
    weights: np.ndarray | None,
    max_joint_step: float,
    on_sample: Callable[[int, Solution, Solution], None] | None = None,
) -> tuple[Solution, Solution, str]:
    """Joint values along a sampled path, each sample starting from the last.

    The first sample is reached by :func:`reach_batch` (the rule, from ``q_from``);
    every later one on the deflected and the rigid boom at once (a batch of two), each
    from its own previous answer and nearest to it, so the trajectory stays on one
    branch. It stops at the first sample the deflected boom cannot meet, or whose
    answer moves a joint more than ``max_joint_step`` from the previous sample (a
    branch change or a singular pose). ``on_sample(k, bent, rigid)`` is told of every
    sample as it is done.

    Returns:
        The deflected boom's answers and the rigid boom's for the samples done, and
        why the path stopped early (empty when it did not).
    """
    k_all = position.shape[0]
    first_pitch = None if pitch is None else pitch[:1]
    bent, rigid = reach_batch(engine, position[:1], first_pitch, q_from, weights)
    if not bent.met[0]:
        return bent.select(slice(0, 0)), rigid.select(slice(0, 0)), _miss_reason(0, bent, position)
    bents, rigids = [bent], [rigid]
    if on_sample is not None:
        on_sample(0, bent, rigid)
    reason = ""
    # Each sample a batch of two rows, the deflected boom's then the rigid one's: their
    # targets, pitches and flags made once, and each sample's answers the next one's start.
    pairs = np.repeat(position, 2, axis=0)
    pair_pitch = None if pitch is None else np.repeat(pitch, 2)
    flags = np.array([True, False])
    previous = np.stack([bent.q[0], rigid.q[0]])
    for k in range(1, k_all):
        sol = solve(
            engine,
            pairs[2 * k : 2 * k + 2],
            previous,
            previous,
            None if pair_pitch is None else pair_pitch[2 * k : 2 * k + 2],
            flags,
            weights,
        )
        b, r = sol.select(slice(0, 1)), sol.select(slice(1, 2))
        if not b.met[0]:
            reason = _miss_reason(k, b, position)
            break
        jump = np.abs(b.q[0] - previous[0])
        if jump.max() > max_joint_step:
            col = int(jump.argmax())
            reason = (
                f"sample {k}: joint {engine.boom.joint_names[col]} would move "
                f"{math.degrees(float(jump[col])):.3g}° from the previous sample (more than "
                f"{math.degrees(max_joint_step):.3g}°): a change of solution branch or a singular "
                "pose; sample the path finer (step) or move the waypoints away from it"
            )
            break
        bents.append(b)
        rigids.append(r)
        previous = sol.q
        if on_sample is not None:
            on_sample(k, b, r)
    return stack(bents), stack(rigids), reason


def _miss_reason(k: int, sol: Solution, position: np.ndarray) -> str:
    where = ", ".join(f"{v:.4f}" for v in position[k])
    text = (
        f"sample {k} at ({where}) m is out of reach of the deflected boom within the joint "
        f"ranges: it comes within {sol.position_error[0]:.4g} m"
    )
    if sol.pitch_error[0] > PITCH_TOL * 10:
        text += f" (pitch off by {math.degrees(float(sol.pitch_error[0])):.3g}°)"
    return text


def stack(parts: list[Solution]) -> Solution:
    """The solutions ``parts`` one after another."""
    return Solution.trusted(
        **{name: np.concatenate([getattr(p, name) for p in parts]) for name in _FIELDS}
    )


@dataclass(frozen=True)
class Reach:
    """Joint commands that put the deflected endpoint on a target.

    Attributes:
        joint_names: names of the joints of q.
        theory: the statics the command was computed with.
        target: the endpoint target, base frame [m], (3,).
        pitch_target: the last link's inclination asked for [rad], or ``None``.
        q_from: the reference pose of the redundancy rule [rad], (nv,).
        q_command: the joint values to command [rad] ([m] for prismatic joints), (nv,).
        endpoint_deflected: the deflected endpoint at ``q_command`` [m], (3,).
        pitch: the deflected last link's inclination at ``q_command`` [rad]; NaN for
            a frame on its joint's axis (no direction of the last link defines one).
        limited: joints on a limit at ``q_command``.
        rigid_q: the rigid inverse kinematics' answer for the target (same rule), (nv,).
        rigid_reaches: whether the rigid boom can reach the target at all.
        rigid_endpoint_deflected: where the bent boom's endpoint is at ``rigid_q`` [m], (3,).
    """

    joint_names: tuple[str, ...]
    theory: str
    target: np.ndarray
    pitch_target: float | None
    q_from: np.ndarray
    q_command: np.ndarray
    endpoint_deflected: np.ndarray
    pitch: float
    limited: tuple[str, ...]
    rigid_q: np.ndarray
    rigid_reaches: bool
    rigid_endpoint_deflected: np.ndarray

    def __post_init__(self) -> None:
        nv = len(self.joint_names)
        check_shapes(
            self,
            {
                "target": (3,),
                "q_from": (nv,),
                "q_command": (nv,),
                "endpoint_deflected": (3,),
                "rigid_q": (nv,),
                "rigid_endpoint_deflected": (3,),
            },
        )

    @property
    def residual(self) -> float:
        """|deflected endpoint − target| at the command [m]."""
        return float(np.linalg.norm(self.endpoint_deflected - self.target))

    @property
    def rigid_miss(self) -> float:
        """|deflected endpoint − target| at the rigid answer [m]: what ignoring bending costs."""
        return float(np.linalg.norm(self.rigid_endpoint_deflected - self.target))

    def to_dict(self) -> dict[str, object]:
        """The JSON form, SI units."""
        return {
            "theory": self.theory,
            "target": self.target.tolist(),
            "pitch_target": self.pitch_target,
            "q_from": self.q_from.tolist(),
            "q_command": self.q_command.tolist(),
            "endpoint": {"deflected": self.endpoint_deflected.tolist()},
            "pitch": None if math.isnan(self.pitch) else self.pitch,
            "residual": self.residual,
            "limited": list(self.limited),
            "rigid_ik": {
                "q": self.rigid_q.tolist(),
                "reaches": self.rigid_reaches,
                "endpoint_deflected": self.rigid_endpoint_deflected.tolist(),
                "miss": self.rigid_miss,
            },
        }


@dataclass(frozen=True)
class Trajectory:
    """A joint trajectory whose deflected endpoint follows a sampled polyline.

    What :meth:`boomkit.Boom.path` returns (``Path`` before, which shadowed
    :class:`pathlib.Path`; that name still works, with a deprecation warning).

    Attributes:
        joint_names: names of the joints of q.
        theory: the statics the commands were computed with.
        s: arc length of each sample along the polyline [m], (k,).
        target: the samples, base frame [m], (k, 3).
        pitch_target: their pitch [rad], (k,), or ``None``.
        q: the commands [rad], (k, nv).
        endpoint: the deflected endpoint at each command [m], (k, 3).
        rigid_q: the rigid inverse kinematics' answers, followed alike [rad], (k, nv).
        rigid_endpoint_deflected: the bent boom's endpoint at ``rigid_q`` [m], (k, 3).
        planned: samples the whole path has (k when it was not stopped).
        stopped: why the path stopped before its end; empty when it did not.
        load: the load case the commands were computed under (``None``: not known).
        boom: the name of the boom (its URDF's robot) they were computed for.
    """

    joint_names: tuple[str, ...]
    theory: str
    s: np.ndarray
    target: np.ndarray
    pitch_target: np.ndarray | None
    q: np.ndarray
    endpoint: np.ndarray
    rigid_q: np.ndarray
    rigid_endpoint_deflected: np.ndarray
    planned: int
    stopped: str = ""
    load: Load | None = None
    boom: str = ""

    def __post_init__(self) -> None:
        k, nv = np.shape(self.s)[0], len(self.joint_names)
        check_shapes(
            self,
            {
                "target": (k, 3),
                "q": (k, nv),
                "endpoint": (k, 3),
                "rigid_q": (k, nv),
                "rigid_endpoint_deflected": (k, 3),
            },
        )

    @property
    def miss(self) -> np.ndarray:
        """|deflected endpoint − sample| [m], (k,)."""
        return np.linalg.norm(self.endpoint - self.target, axis=1)

    @property
    def rigid_miss(self) -> np.ndarray:
        """|bent endpoint at the rigid answer − sample| [m], (k,)."""
        return np.linalg.norm(self.rigid_endpoint_deflected - self.target, axis=1)

    @property
    def dq(self) -> np.ndarray:
        """Each joint's change from the previous sample (0 at the first) [rad], (k, nv)."""
        return np.diff(self.q, axis=0, prepend=self.q[:1])


def read_waypoints(path: str | pathlib.Path) -> tuple[np.ndarray, np.ndarray | None]:
    """Read a waypoint CSV: columns ``x, y, z`` in metres and, optionally, ``pitch`` in degrees.

    Returns:
        The waypoints [m] (m, 3) and their pitch [rad] (m,) or ``None``.

    Raises:
        FileError: missing file or columns, a cell that is not a finite number, no rows;
            with row and column.
    """
    name = str(path)
    header, rows = read_table(path, "the waypoint CSV")
    known = ("x", "y", "z", "pitch")
    unknown = [h for h in header if h not in known]
    missing = [h for h in ("x", "y", "z") if h not in header]
    if unknown or missing:
        what = (
            f"unknown column(s) {', '.join(unknown)}"
            if unknown
            else f"missing column(s) {', '.join(missing)}"
        )
        raise FileError(name, f"{what}; expected x, y, z [m] and optionally pitch [deg]")
    cols = [c for c in known if c in header]
    values = table_numbers(path, header, rows, cols)
    pitch = np.radians(values[:, 3]) if "pitch" in cols else None
    return values[:, :3].copy(), pitch


def path_csv(
    path: Trajectory,
    angular: np.ndarray,
    first: int = 0,
    previous: np.ndarray | None = None,
    header: bool = True,
) -> str:
    """The trajectory as CSV text: one row per sample, units in the column names.

    Angles in degrees (lengths in metres for prismatic joints), as a study's columns.
    Each row ends with what the commands hold for (:data:`ORIGIN_COLUMNS`): the boom's
    name, its joints (``|``-separated) and the theory, then the load case's columns as a
    study has them, so that ``view --path`` can tell a trajectory of another boom or
    load. A trajectory written block by block gives each block after the first its first
    sample's number, the command before it (for ``dq``) and no header.

    Args:
        path: the trajectory, or one block of it.
        angular: which joints are angles.
        first: the number of its first sample.
        previous: the command of the sample before it [rad], (nv,), if any.
        header: start with the column names.
    """
    nv = len(path.joint_names)
    unit = ["deg" if a else "m" for a in angular]

    def user(values: np.ndarray) -> np.ndarray:
        return np.where(angular, np.degrees(values), values)

    cols = ["sample", "s_m", "target_x_m", "target_y_m", "target_z_m"]
    blocks = [path.s[:, None], path.target]
    if path.pitch_target is not None:
        cols.append("pitch_deg")
        blocks.append(np.degrees(path.pitch_target)[:, None])
    cols += [f"q{k}_{unit[k]}" for k in range(nv)]
    cols += [f"deflected_{a}_m" for a in "xyz"] + ["miss_m"]
    cols += [f"rigid_q{k}_{unit[k]}" for k in range(nv)] + ["rigid_ik_miss_m"]
    cols += [f"dq{k}_{unit[k]}" for k in range(nv)]
    blocks += [user(path.q), path.endpoint, path.miss[:, None], user(path.rigid_q)]
    before = path.q[:1] if previous is None else np.asarray(previous, dtype=float)[None]
    blocks += [path.rigid_miss[:, None], user(np.diff(path.q, axis=0, prepend=before))]
    table = np.concatenate(blocks, axis=1)
    names, values = study_columns([path.load or Load()])
    cols += [*ORIGIN_COLUMNS, *names]
    # Text cells: the boom and theory are names, never commas (the URDF and the registry
    # refuse them in neither, so they are quoted by the csv module's rule if they are).
    tail = io.StringIO()
    csv.writer(tail, lineterminator="").writerow(
        [path.boom, "|".join(path.joint_names), path.theory]
        + ["" if v is None else f"{v:.12g}" for v in values[0]]
    )
    origin = tail.getvalue()
    lines = [",".join(cols)] if header else []
    for k, row in enumerate(table, start=first):
        lines.append(f"{k}," + ",".join(f"{v:.12g}" for v in row) + "," + origin)
    return "".join(line + "\n" for line in lines)


def read_trajectory(
    path: str | pathlib.Path,
    joint_names: tuple[str, ...],
    angular: np.ndarray,
    load: Load | None = None,
    theory: str | None = None,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Read back a trajectory CSV written by :func:`path_csv` (``boomkit path``).

    A trajectory of another number of joints, or (where the file names them, as files
    written since issue 21 do) of other joints, is refused. One computed under another
    load case or theory than ``load`` and ``theory`` (when given) is read with a warning:
    the bends drawn for it are not those its commands were computed for. Files without
    these columns (older ones) are read as they are.

    Args:
        path: the CSV.
        joint_names: the boom's joints.
        angular: which of them are angles.
        load: the load case it is to be drawn under, checked against the file's.
        theory: the theory it is to be drawn with, checked against the file's.

    Returns:
        The samples [m] (k, 3), the commands (k, nv) and the rigid IK answers (k, nv),
        in [rad] ([m] for prismatic joints).

    Raises:
        FileError: not such a file for a boom of these joints.
    """
    nv = len(joint_names)
    unit = ["deg" if a else "m" for a in angular]
    columns = [f"target_{a}_m" for a in "xyz"]
    columns += [f"q{k}_{unit[k]}" for k in range(nv)]
    columns += [f"rigid_q{k}_{unit[k]}" for k in range(nv)]
    header, rows = read_table(path, "the trajectory CSV")
    expected = f"a trajectory written by `boomkit path` for a boom of {nv} joints"
    expected += f" ({', '.join(joint_names)})"
    joints = sorted({int(m[1]) for h in header if (m := _JOINT_COLUMN.fullmatch(h))})
    if joints and joints != list(range(nv)):
        which = (
            f"{len(joints)} joint(s) (q0 … q{joints[-1]})"
            if joints == list(range(len(joints)))
            else "the joint columns " + ", ".join(f"q{k}" for k in joints[:8])
            + (" …" if len(joints) > 8 else "")
        )  # fmt: skip
        raise FileError(
            str(path),
            f"its commands are for {which}: expected {expected}; view it with the boom it "
            "was computed for",
        )
    missing = [c for c in columns if c not in header]
    if missing:
        raise FileError(
            str(path),
            f"missing column(s) {', '.join(missing[:4])}{' …' if len(missing) > 4 else ''}: "
            f"expected {expected}",
        )
    origin = _origin(path, header, rows)
    if "joints" in origin and origin["joints"] != "|".join(joint_names):
        raise FileError(
            str(path),
            f"its commands are for the joints {origin['joints'].replace('|', ', ')}: "
            f"expected {expected}; view it with the boom it was computed for",
        )
    _check_origin(path, header, rows, origin, load, theory)
    values = table_numbers(path, header, rows, columns)

    def si(block: np.ndarray) -> np.ndarray:
        return np.where(angular, np.radians(block), block)

    return values[:, :3], si(values[:, 3 : 3 + nv]), si(values[:, 3 + nv :])


#: The columns a trajectory ends with, before its load columns: what it was computed for.
ORIGIN_COLUMNS = ("boom", "joints", "theory")
#: A command column: ``q3_deg``, ``q0_m`` (not ``rigid_q3_deg`` or ``dq3_deg``).
_JOINT_COLUMN = re.compile(r"q(\d+)_(deg|m)")


def _origin(path: str | pathlib.Path, header: list[str], rows: list[list[str]]) -> dict[str, str]:
    """The file's one value of each origin column it has (see :data:`ORIGIN_COLUMNS`).

    Raises:
        FileError: a column with several values (rows of several trajectories).
    """
    out = {}
    for name in ORIGIN_COLUMNS:
        if name in header:
            k = header.index(name)
            found = {row[k].strip() for row in rows if k < len(row)}
            if len(found) > 1:
                raise FileError(
                    str(path),
                    f"column '{name}' holds {len(found)} values: rows of several trajectories; "
                    "give one trajectory written by `boomkit path`",
                )
            if found:
                out[name] = found.pop()
    return out


def _check_origin(
    path: str | pathlib.Path,
    header: list[str],
    rows: list[list[str]],
    origin: dict[str, str],
    load: Load | None,
    theory: str | None,
) -> None:
    """Warn, in one line, when a trajectory is drawn under another theory or load case."""
    differ = []
    if theory is not None and "theory" in origin and origin["theory"] != theory:
        differ.append(f"--theory {origin['theory']} (drawn with {theory})")
    if load is not None and "theory" in origin:
        for column in file_load_columns(str(path), header, rows, load, FileError):
            if column.agrees:
                continue
            was = ", ".join(
                "URDF masses" if f is None else f"{f:g}"
                for f in sorted(column.found, key=lambda f: (f is not None, f or 0.0))
            )
            now = "URDF masses" if column.expected is None else f"{column.expected:g}"
            differ.append(f"{column.name} {was} (drawn with {now})")
    if differ:
        warnings.warn(
            f"{path}: the trajectory was computed with {'; '.join(differ)}: the bent boom "
            "drawn is not the one its commands were computed for; give the options it was "
            "computed with",
            UserWarning,
            stacklevel=2,
        )


def __getattr__(name: str) -> object:
    # The old name of Trajectory, deprecated.
    if name == "Path":
        warnings.warn(
            "boomkit.targets.Path is now boomkit.Trajectory (Path shadowed pathlib.Path)",
            DeprecationWarning,
            stacklevel=2,
        )
        return Trajectory
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
