"""The one study pipeline: a chunk of poses evaluated, checked, compensated, as arrays.

Every study goes through :func:`compute_chunk` — ``boomkit study`` (:mod:`boomkit.study`,
its writers in :mod:`boomkit.rows` and :mod:`boomkit.parquet`), :meth:`boomkit.Boom.study`
and the design sweep (:mod:`boomkit.sweep`, through :meth:`~boomkit.Boom.study`) — and
every parallel run through :func:`chunk_results` (this process, worker processes, or a
Dask cluster), so the numbers do not depend on who asked or where they were computed.

An implausible pose (a deflection beyond a quarter of the boom's length, or a link's own
tip rotation beyond 0.3 rad: a unit slip is likelier than a boom) is left out of its
chunk, which names it (:attr:`ChunkArrays.refused`, :attr:`ChunkArrays.refusal`), unless
the plan allows large deflections. What a caller does with that is one rule: a study
writes the other rows and counts the refused poses, as it counts the poses outside the
joint limits; :meth:`boomkit.Boom.study`, strict on its input as for joint limits, raises.

A pose a cylinder cannot hold (at its dead centre, or where it cannot reach the length its
force needs: :attr:`boomkit.states.BatchState.dead_centre`) is no input's fault but one
pose's: a study leaves it out of its rows and counts it (:attr:`ChunkArrays.dead_centre`),
:meth:`boomkit.Boom.study` keeps it flagged (:attr:`StudyArrays.refused`), never an error
for the batch.
"""

from __future__ import annotations

import contextlib
import ctypes
import os
import signal
import sys
import threading
import time
from collections.abc import Generator, Iterable, Iterator, Sequence
from dataclasses import dataclass, field
from typing import Any, Protocol

import numpy as np

from boomkit.cluster import CHUNKS_PER_TASK, connect, ordered_map
from boomkit.compensation import METHODS, BatchCompensation, compensate_batch
from boomkit.deflection import Engine
from boomkit.errors import BoomkitError, ImplausibleDeflection
from boomkit.extras import need
from boomkit.files import signals_deferred
from boomkit.model import FlexLink, Load
from boomkit.sensors import Inclinometers, fit_coefficients, fit_dtheta, inclinations
from boomkit.states import DEFAULT_THEORY, THEORIES, BatchState, check_shapes
from boomkit.stress import utilisations, utilised

__all__ = [
    "BoomChunks",
    "ChunkArrays",
    "ChunkSource",
    "Plan",
    "StudyArrays",
    "chunk_results",
    "chunks",
    "compute_chunk",
    "data_columns",
    "implausible_error",
]


class HasEngines(Protocol):
    """What a chunk needs of a :class:`boomkit.Boom`."""

    @property
    def joint_names(self) -> tuple[str, ...]:
        """Names of the joints of q."""
        ...

    @property
    def flex_links(self) -> tuple[FlexLink, ...]:
        """The links that bend."""
        ...

    def engine(
        self,
        load: Load | None = None,
        frame: str | None = None,
        backend: str = "vector",
        theory: str = DEFAULT_THEORY,
    ) -> Engine:
        """The engine of a load case."""
        ...


@dataclass(frozen=True)
class Plan:
    """What every chunk of a study computes (a :class:`boomkit.study.Study` without files).

    Attributes:
        loads: the load cases, indexed by a chunk's ``case``.
        methods: compensation methods, each adding its columns.
        frame: the endpoint frame (the boom's default when ``None``).
        sensors: inclinometer layout for the sensor columns (method ③), or ``None``.
        fractions: fractions of each span where the slopes are wanted when ``sensors``
            is ``None`` (:attr:`StudyArrays.slopes`).
        seed: seed of the sensor noise.
        theory: ``linear`` or ``second-order`` statics.
        allow_large_deflection: keep implausible poses instead of leaving them out.
        keep: keep the engine's arrays and the compensations
            (:attr:`ChunkArrays.arrays`, for :meth:`boomkit.Boom.study`) instead of
            the columns.
        utilisation: with ``keep``, also compute every link's utilisation
            (:attr:`StudyArrays.utilisation`); the columns have it for every link that
            gives ``W`` and ``f_y`` whatever this says.
    """

    loads: tuple[Load, ...] = (Load(),)
    methods: tuple[str, ...] = ("exact",)
    frame: str | None = None
    sensors: Inclinometers | None = None
    fractions: tuple[float, ...] = ()
    seed: int = 0
    theory: str = DEFAULT_THEORY
    allow_large_deflection: bool = False
    keep: bool = False
    utilisation: bool = False

    def __post_init__(self) -> None:
        unknown = [m for m in self.methods if m not in METHODS]
        if unknown:
            raise BoomkitError(f"unknown method(s) {', '.join(unknown)}; use {', '.join(METHODS)}")
        if self.theory not in THEORIES:
            raise BoomkitError(f"unknown theory '{self.theory}'; use {' or '.join(THEORIES)}")


@dataclass(frozen=True)
class StudyArrays:
    """The per-pose numbers of a study (what :meth:`boomkit.Boom.study` returns).

    Attributes:
        q: joint values [rad], (n, nv).
        endpoint_rigid: rigid endpoint [m], (n, 3).
        endpoint_deflected: deflected endpoint [m], (n, 3).
        gravity_torque: g(q) [N·m], (n, nv).
        static_torque: holding torques with the external loads [N·m], (n, nv).
        tip_displacement: each flexible link's own tip displacement, beam frame [m],
            (n, nlinks, 3).
        tip_rotation: each flexible link's own tip rotation about its joint axis [rad],
            (n, nlinks).
        spans: current spans [m], (n, nlinks).
        slopes: own luffing slopes at the sensor fractions [rad], (n, nlinks, k).
        utilisation: each link's largest stress over f_y, (n, nlinks); NaN unless asked
            for (``Boom.study(utilisation=True)``) and for links without ``W`` or ``f_y``.
        refused: poses a cylinder cannot hold (at dead centre, or out of its reach),
            (n,) bool: their numbers are placeholders, not an answer.
    """

    q: np.ndarray
    endpoint_rigid: np.ndarray
    endpoint_deflected: np.ndarray
    gravity_torque: np.ndarray
    static_torque: np.ndarray
    tip_displacement: np.ndarray
    tip_rotation: np.ndarray
    spans: np.ndarray
    slopes: np.ndarray
    utilisation: np.ndarray
    refused: np.ndarray | None = None

    def __post_init__(self) -> None:
        n, nv = np.shape(self.q)
        if self.refused is None:
            object.__setattr__(self, "refused", np.zeros(n, dtype=bool))
        nl = np.shape(self.spans)[1]
        check_shapes(
            self,
            {
                "endpoint_rigid": (n, 3),
                "endpoint_deflected": (n, 3),
                "gravity_torque": (n, nv),
                "static_torque": (n, nv),
                "tip_displacement": (n, nl, 3),
                "tip_rotation": (n, nl),
                "slopes": (n, nl, np.shape(self.slopes)[2]),
                "utilisation": (n, nl),
                "refused": (n,),
            },
        )

    @classmethod
    def of(cls, state: BatchState, utilisation: np.ndarray | None = None) -> StudyArrays:
        """The per-pose numbers of an engine state (and its utilisations, if computed)."""
        if utilisation is None:
            utilisation = np.full(state.spans.shape, np.nan)
        return cls(
            q=state.q,
            endpoint_rigid=state.endpoint_rigid,
            endpoint_deflected=state.endpoint_deflected,
            gravity_torque=state.gravity_torque,
            static_torque=state.static_torque,
            tip_displacement=state.tip_displacement,
            tip_rotation=state.tip_rotation,
            spans=state.spans,
            slopes=state.slopes,
            utilisation=utilisation,
            refused=state.dead_centre,
        )

    @property
    def deviation_vector(self) -> np.ndarray:
        """Deflected − rigid endpoint [m], (n, 3)."""
        return self.endpoint_deflected - self.endpoint_rigid

    @property
    def deviation(self) -> np.ndarray:
        """|deflected − rigid| endpoint [m], (n,)."""
        return np.linalg.norm(self.deviation_vector, axis=1)


@dataclass(frozen=True)
class ChunkArrays:
    """The rows of one work item (poses under one load case) as arrays, and their counts.

    Attributes:
        case: the load case's index in the plan's loads.
        pose: each row's pose index in the study, (n,) int64.
        columns: the numeric and string columns after the load columns, in the order
            of the header (:func:`data_columns`): (n,) float64 in the SI unit its name
            states, (n,) int64 for counts, (n,) str (object) for the ``*_limited``
            columns (the clamped joints, ``|``-separated). Empty when no row is left,
            or when the plan keeps the arrays instead.
        clamped: rows where some method clamped a joint.
        refused: pose indices left out as implausible deflections, (r,) int64.
        inaccurate: rows outside the accuracy of the study's theory (not counted, 0,
            when the plan keeps the arrays instead: :meth:`boomkit.Boom.study` reads no
            count of them).
        refusal: the error of the first refused pose (``None`` when none was refused).
        arrays: the engine's numbers of the rows, when the plan keeps them.
        compensations: each method's compensation of the rows, when the plan keeps them.
        dead_centre: poses a cylinder cannot hold (at dead centre, or out of its
            reach): left out of the rows, or, when the plan keeps the arrays, kept
            with placeholder numbers and flagged (:attr:`StudyArrays.refused`).
    """

    case: int
    pose: np.ndarray
    columns: dict[str, np.ndarray]
    clamped: int
    refused: np.ndarray
    inaccurate: int
    refusal: ImplausibleDeflection | None = None
    arrays: StudyArrays | None = field(default=None, repr=False)
    compensations: dict[str, BatchCompensation] | None = field(default=None, repr=False)
    dead_centre: int = 0

    def __post_init__(self) -> None:
        n = np.shape(self.pose)[0]
        check_shapes(self, {"pose": (n,)})
        for name, column in self.columns.items():
            if np.shape(column) != (n,):
                raise ValueError(
                    f"ChunkArrays column {name} has shape {np.shape(column)}, expected {(n,)}"
                )

    @property
    def rows(self) -> int:
        """Rows of the chunk."""
        return int(np.shape(self.pose)[0])


def data_columns(boom: HasEngines, plan: Plan) -> list[str]:
    """The names of a chunk's columns (after ``pose`` and the load columns), units in them."""
    nv = len(boom.joint_names)
    links = [f.name for f in boom.flex_links]
    cols = [f"q{k}_deg" for k in range(nv)]
    cols += [f"rigid_{a}_m" for a in "xyz"] + [f"deflected_{a}_m" for a in "xyz"]
    cols += ["deviation_m"]
    for name in links:
        cols += [f"{name}_w_m", f"{name}_tip_rotation_rad"]
    cols += [f"gravity_tau{k}_Nm" for k in range(nv)]
    cols += [f"static_tau{k}_Nm" for k in range(nv)]
    # Only links that give W and f_y: the rows of other booms stay as they were.
    cols += [f"{f.name}_utilisation" for f in boom.flex_links if utilised(f.spec)]
    for m in plan.methods:
        cols += [f"{m}_dq{k}_rad" for k in range(nv)]
        cols += [f"{m}_residual_m", f"{m}_iterations", f"{m}_limited"]
    if plan.sensors is not None:
        for name in links:
            cols += [f"{name}_model_dtheta_rad", f"{name}_fit_dtheta_rad", f"{name}_fit_error"]
        # The readings themselves, as `calibrate --inclinometers` reads them.
        k = len(plan.sensors.fractions)
        cols += [f"{name}_gamma{j}_deg" for name in links for j in range(1, k + 1)]
    if plan.theory == "second-order":
        cols += ["second_order_iterations"]
    return cols


def implausible_error(state: BatchState, i: int, pose: int) -> ImplausibleDeflection:
    """The error that names pose ``i`` of ``state`` (``pose`` its index in the study)."""
    return ImplausibleDeflection(
        float(state.deviation[i]),
        float(state.boom_length[i]),
        float(state.largest_rotation[i]),
        pose,
    )


def _limited(names: Sequence[str], limited: np.ndarray) -> np.ndarray:
    """The clamped joints of each row, ``|``-separated (empty when none), (n,) object."""
    out = np.full(limited.shape[0], "", dtype=object)
    for i in np.flatnonzero(limited.any(axis=1)).tolist():
        out[i] = "|".join(n for n, hit in zip(names, limited[i], strict=True) if hit)
    return out


def sag_direction(engine: Engine, state: BatchState) -> np.ndarray:
    """Which way along its beam y axis each link sags: −1 or +1, (n, links).

    A link's ``LINK_w_m`` is its own tip deflection in the luffing plane (along beam y),
    sag positive: the tip moving to the side of the span that faces the ground. Beam y
    (z × x, z the joint axis) points up for a link reaching outward, so there sag is −y;
    a link folded back beyond the vertical has y pointing down, and sag is +y. A link
    exactly upright (y level) keeps the outward link's sign.
    """
    gravity = engine.case.gravity
    up = -gravity / np.linalg.norm(gravity)
    y = np.stack(
        [state.oMi_rigid[:, t.link.joint_id, :3, :3] @ t.link.jRb[:, 1] for t in engine.tables],
        axis=1,
    ).reshape(state.q.shape[0], len(engine.tables), 3)
    return np.where(y @ up >= -1e-9, -1.0, 1.0)


def compute_chunk(
    boom: HasEngines, plan: Plan, case: int, start: int, q: np.ndarray
) -> ChunkArrays:
    """Poses ``q`` under load case ``case``: evaluated, checked for implausible ones, compensated.

    Args:
        boom: the boom.
        plan: what to compute.
        case: the load case's index in ``plan.loads``.
        start: the study index of the first pose.
        q: joint values [rad], (n, nv), within the ranges (the caller checks them).

    Returns:
        The rows' columns; the implausible poses are left out and named, unless
        ``plan.allow_large_deflection``.
    """
    load_case = plan.loads[case]
    fractions = plan.fractions if plan.sensors is None else plan.sensors.fractions
    engine = boom.engine(load_case, plan.frame, theory=plan.theory)
    check = not plan.allow_large_deflection
    # The accuracy counts (the Euler ratios they read) are for the rows a study writes:
    # the arrays a plan keeps (Boom.study) carry neither.
    state = engine.evaluate(
        q, sensor_fractions=fractions, skip_implausible=check, ratios=not plan.keep
    )
    index = start + np.arange(q.shape[0], dtype=np.int64)
    refused = index[:0]
    refusal = None
    # Poses a cylinder cannot hold: left out of the rows (counted), or kept flagged with
    # placeholder numbers in the arrays a plan keeps; never an error for the batch.
    unheld = state.dead_centre
    dead = int(unheld.sum())
    if check:
        bad = state.implausible() & ~unheld
        if bad.any():
            first = int(np.flatnonzero(bad)[0])
            refusal = implausible_error(state, first, int(index[first]))
            refused = index[bad]
            keep = ~bad
            state, q, index, unheld = state.select(keep), q[keep], index[keep], unheld[keep]
    if dead and not plan.keep:
        held = ~unheld
        state, q, index = state.select(held), q[held], index[held]
    n = q.shape[0]
    if not n:
        return ChunkArrays(case, index, {}, 0, refused, 0, refusal, dead_centre=dead)
    inaccurate = 0
    if plan.keep and unheld.any():
        held = ~unheld
        live = state.select(held)
        comps = {
            m: _spread(compensate_batch(engine, q[held], m, target=live), held, q)
            for m in plan.methods
        }
    else:
        if not plan.keep:
            inaccurate = int(state.inaccurate().sum())
        comps = {m: compensate_batch(engine, q, m, target=state) for m in plan.methods}
    clamped = int(np.any([c.limited.any(axis=1) for c in comps.values()], axis=0).sum())
    if plan.keep:
        arrays = StudyArrays.of(state, utilisations(engine, state) if plan.utilisation else None)
        return ChunkArrays(
            case, index, {}, clamped, refused, inaccurate, refusal, arrays, comps, dead
        )
    # The paper's w: the link's own tip deflection, sag positive.
    down = sag_direction(engine, state)
    w = down * state.tip_displacement[:, :, 1]
    blocks: list[np.ndarray] = [
        np.degrees(q),
        state.endpoint_rigid,
        state.endpoint_deflected,
        state.deviation[:, None],
        np.stack([w, state.tip_rotation], axis=2).reshape(n, -1),
        state.gravity_torque,
        state.static_torque,
    ]
    stressed = [k for k, f in enumerate(boom.flex_links) if utilised(f.spec)]
    if stressed:
        blocks.append(utilisations(engine, state, stressed))
    for c in comps.values():
        blocks += [c.dq, c.residual[:, None], c.iterations[:, None]]
        blocks.append(_limited(boom.joint_names, c.limited))
    if plan.sensors is not None:
        # The paper's Δθ = w / L in the beam frame's sense (as the readings are fitted),
        # whichever way the link points.
        model = -state.tip_displacement[:, :, 1] / state.spans
        gamma = _gamma(plan, engine, state, case, start)
        fit = fit_dtheta(fit_coefficients(plan.sensors.fractions, gamma))
        with np.errstate(divide="ignore", invalid="ignore"):
            error = (model - fit) / model
        blocks.append(np.stack([model, fit, error], axis=2).reshape(n, -1))
        blocks.append(np.degrees(gamma).reshape(n, -1))
    if plan.theory == "second-order":
        blocks.append(np.asarray(state.iterations)[:, None])
    parts: list[np.ndarray] = []
    for block in blocks:
        parts.extend([block] if block.ndim == 1 else [block[:, j] for j in range(block.shape[1])])
    columns = dict(zip(data_columns(boom, plan), parts, strict=True))
    return ChunkArrays(
        case, index, columns, clamped, refused, inaccurate, refusal, dead_centre=dead
    )


def _spread(comp: BatchCompensation, held: np.ndarray, q: np.ndarray) -> BatchCompensation:
    """A compensation of the poses ``held`` only, as one of all poses ``q`` (n, nv).

    The poses not held (a cylinder at dead centre) get placeholders: no command change,
    zero elsewhere.
    """
    n = q.shape[0]
    fields: dict[str, Any] = {}
    for name in comp.__dataclass_fields__:
        value = getattr(comp, name)
        if isinstance(value, np.ndarray):
            full = q.copy() if name in ("q_target", "q_command") else None
            if full is None:
                full = np.zeros((n, *value.shape[1:]), dtype=value.dtype)
            full[held] = value
            value = full
        fields[name] = value
    return type(comp)(**fields)


def _gamma(plan: Plan, engine: Engine, state: BatchState, case: int, start: int) -> np.ndarray:
    """Simulated readings relative to each link's reference, with noise [rad], (n, nl, k)."""
    sensors = plan.sensors
    assert sensors is not None
    n, nl, k = state.slopes.shape
    errors = np.zeros((n, nl, k + 2))
    errors[..., 1 : k + 1] = np.radians(sensors.bias_deg)
    if sensors.noise_deg > 0:
        # Seeded by chunk position, so that any split into workers gives the same draws.
        rng = np.random.default_rng([plan.seed, case, start])
        errors[..., : k + 1] += rng.normal(0.0, np.radians(sensors.noise_deg), size=(n, nl, k + 1))
    reference, angles, _ = inclinations(engine, state, errors)
    return angles - reference[..., None]


class ChunkSource(Protocol):
    """What computes chunks: a :class:`boomkit.study.Study`, or a :class:`BoomChunks`."""

    def chunk(self, case: int, start: int, q: np.ndarray) -> ChunkArrays:
        """The rows of poses ``q`` (indices from ``start``) under load case ``case``."""
        ...

    def portable(self) -> ChunkSource:
        """This source as it can travel to a worker on another machine."""
        ...


@dataclass(frozen=True)
class BoomChunks:
    """The chunks of a plan on a loaded boom (what :meth:`boomkit.Boom.study` computes).

    Attributes:
        boom: the boom (it travels without its engines, and builds them again there).
        plan: what to compute.
    """

    boom: HasEngines
    plan: Plan

    def chunk(self, case: int, start: int, q: np.ndarray) -> ChunkArrays:
        """The rows of poses ``q`` (indices from ``start``) under load case ``case``."""
        return compute_chunk(self.boom, self.plan, case, start, q)

    def portable(self) -> BoomChunks:
        """Itself: the boom's model travels whole."""
        return self


def chunks(poses: np.ndarray, cases: int, size: int) -> Iterator[tuple[int, int, np.ndarray]]:
    """(case, start, poses) work items, case by case, in order."""
    for case in range(cases):
        for start in range(0, poses.shape[0], size):
            yield case, start, poses[start : start + size]


_WORKER: list[ChunkSource] = []


#: prctl(2)'s option that signals a process when its parent ends (linux/prctl.h).
PR_SET_PDEATHSIG = 1
#: How often a worker without PR_SET_PDEATHSIG looks whether its parent is alive [s].
WATCH_PARENT = 0.5
#: The longest a parallel study's wait for its next chunk holds a Ctrl-C back [s].
WAIT_CHUNK = 0.05
#: The longest an interrupted parallel study waits for its pool to stop [s].
STOP_POOL = 5.0


def _die_with_parent(parent: int) -> None:
    """End this worker the moment its parent (the pid ``parent``) is gone, however it went.

    The pool's queues are pipes every worker holds both ends of: a parent killed with
    SIGKILL leaves its workers blocked on them (and with them the resource tracker,
    which waits for every holder of its pipe) for as long as their chunk takes and
    more. On Linux the kernel kills the worker with its parent (``PR_SET_PDEATHSIG``);
    elsewhere a thread looks at the parent's pid twice a second.
    """
    armed = False
    if sys.platform.startswith("linux"):
        with contextlib.suppress(OSError, AttributeError):
            libc = ctypes.CDLL(None, use_errno=True)
            armed = libc.prctl(PR_SET_PDEATHSIG, signal.SIGKILL, 0, 0, 0) == 0
    if os.getppid() != parent:  # the parent died before the signal was armed
        os._exit(0)
    if armed:
        return

    def watch() -> None:
        while os.getppid() == parent:
            time.sleep(WATCH_PARENT)
        os._exit(0)

    threading.Thread(target=watch, name="boomkit-watch-parent", daemon=True).start()


def _init_worker(source: ChunkSource, parent: int | None = None) -> None:
    if parent is not None:
        _die_with_parent(parent)
    signal.signal(signal.SIGINT, signal.SIG_IGN)  # Ctrl-C is the parent's to handle
    # A worker whose parent is gone (or that the pool ends) leaves quietly: no
    # BrokenPipeError tracebacks on a terminal the user has moved on from.
    signal.signal(signal.SIGPIPE, signal.SIG_DFL)
    signal.signal(signal.SIGTERM, lambda *_: os._exit(0))
    _WORKER[:] = [source]


def _work(item: tuple[int, int, np.ndarray]) -> ChunkArrays:
    return _WORKER[0].chunk(*item)


def _remote_chunk(source: ChunkSource, case: int, start: int, q: np.ndarray) -> ChunkArrays:
    """One work item on a Dask worker (the source, scattered once, loads its boom once)."""
    return source.chunk(case, start, q)


def on_cluster(
    source: ChunkSource, items: Iterable[tuple[int, int, np.ndarray]], scheduler: Any
) -> Generator[ChunkArrays, None, None]:
    """The chunks of ``items`` computed on a Dask cluster, yielded in order.

    The source (a study with its URDF as text, or a boom) goes to every worker once; then
    poses go out and arrays come back chunk by chunk (:func:`boomkit.cluster.ordered_map`).
    Closing the iterator (Ctrl-C) cancels what is outstanding.

    Args:
        source: what computes the chunks.
        items: (case, start, poses) work items.
        scheduler: the scheduler's address (``tcp://HOST:PORT``) or a
            ``distributed.Client`` (then left open).
    """
    distributed = need("distributed")
    own = not isinstance(scheduler, distributed.Client)
    client = connect(scheduler) if own else scheduler
    try:
        yield from ordered_map(
            client, _remote_chunk, source.portable(), items, per_task=CHUNKS_PER_TASK
        )
    finally:
        if own:
            client.close()


def chunk_results(
    source: ChunkSource,
    items: Iterable[tuple[int, int, np.ndarray]],
    jobs: int = 1,
    scheduler: Any = None,
) -> Generator[ChunkArrays, None, None]:
    """The chunks of ``items``, in order, computed here, by worker processes or on Dask.

    Closing the iterator before its end (Ctrl-C, a failed write) stops the work at once:
    the worker processes are terminated, the cluster's outstanding tasks cancelled.

    Args:
        source: what computes the chunks.
        items: (case, start, poses) work items.
        jobs: worker processes (1: this process); not used with a scheduler.
        scheduler: a Dask scheduler's address or ``distributed.Client``, or ``None``.
    """
    if scheduler is not None:
        yield from on_cluster(source, items, scheduler)
        return
    if jobs <= 1:
        for item in items:
            yield source.chunk(*item)
        return
    import multiprocessing

    pool = multiprocessing.get_context("spawn").Pool(
        jobs, initializer=_init_worker, initargs=(source, os.getpid())
    )
    finished = False
    try:
        results = pool.imap(_work, items)
        while True:
            # Each wait for a chunk with Ctrl-C and SIGTERM held back, and raised between
            # the waits (at most WAIT_CHUNK later): raised inside the pool's own locks, they
            # could leave one held, and terminate() below would wait on it for ever.
            with signals_deferred():
                try:
                    chunk = results.next(timeout=WAIT_CHUNK)
                except multiprocessing.TimeoutError:
                    continue
                except StopIteration:
                    break
            yield chunk
        finished = True
    finally:
        if finished:
            pool.close()
            pool.join()
        else:
            # Stopped (5 s at most) before a second signal is taken.
            with signals_deferred():
                _stop_pool(pool)


def _stop_pool(pool: Any) -> None:
    """Stop a pool now (Ctrl-C, SIGTERM, a failed write), waiting :data:`STOP_POOL` s at most.

    ``Pool.terminate`` sends its workers SIGTERM and then joins each of them; a worker
    whose exit stalls would hold the command for ever (seen once in about thirty SIGTERMs
    of ``test_sigterm_ends_a_parallel_study_with_whole_rows_and_no_workers_left`` on the
    development machine: both workers already zombies, the join still waiting; the cause
    was not found). The workers die with this process in any case (``PR_SET_PDEATHSIG``).
    """
    stopping = threading.Thread(target=pool.terminate, name="boomkit-stop-pool", daemon=True)
    stopping.start()
    stopping.join(STOP_POOL)
