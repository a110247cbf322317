"""The Python API: load a boom, evaluate poses.

Example:
    >>> import boomkit
    >>> boom = boomkit.load("urdf/boom_24m_3r.urdf")
    >>> state = boom.pose(np.radians([0, 5, -5, 35]))
    >>> state.deviation  # [m]
"""

from __future__ import annotations

import math
import os
import threading
from collections.abc import Callable, Sequence
from dataclasses import replace
from numbers import Real
from pathlib import Path as FilePath
from typing import TYPE_CHECKING, Any

import numpy as np
import pinocchio as pin

from boomkit import arguments
from boomkit.beam import response
from boomkit.compensation import (
    MAX_ITERATIONS,
    METHODS,
    BatchCompensation,
    Compensation,
    ShapeSource,
    compensate,
)
from boomkit.defaults import MAX_SAMPLES, SAMPLES, STARTS
from boomkit.deflection import Engine, section_placements
from boomkit.errors import (
    ArgumentError,
    JointLimitError,
    LinkNotFound,
    NotABoomModel,
    PoseError,
    UnreachableTarget,
)
from boomkit.model import BoomModel, FlexLink, Load, load_model
from boomkit.states import DEFAULT_THEORY, BatchState, PoseState

# The study's pipeline (with the Dask client and the sensors), the endpoint solvers and
# the worst-case search are imported by the methods that use them: `boomkit pose` and a
# controller's `Boom.pose` do not wait for them (:data:`StudyArrays` loads on first use).
if TYPE_CHECKING:
    from boomkit.compensator import Compensator, TargetCompensator
    from boomkit.info import BoomInfo
    from boomkit.pipeline import Plan, StudyArrays
    from boomkit.targets import Reach, Solution, Trajectory
    from boomkit.worst import Worst

__all__ = ["Boom", "StudyArrays", "load"]

#: The load case of URDF masses alone, made once (a Load checks itself when made).
_NO_LOAD = Load()
#: Slack on joint limits, so that a limit typed in degrees still passes [rad].
LIMIT_SLACK = 1e-9
#: Poses evaluated at once inside :meth:`Boom.study`: memory stays bounded, and the
#: engine's arrays stay in the processor's cache (measured fastest at about a thousand).
STUDY_CHUNK = 1024
#: Largest target coordinate [m]: beyond it, a unit slip is likelier than a boom.
MAX_TARGET = 1e4
#: Most samples a path takes unless told otherwise (``max_samples``, --max-samples):
#: minutes of work at the rates below.
MAX_PATH_SAMPLES = 100_000
#: What a path sample costs [s], as ``scripts/bench.py`` measures it (3.6 ms; second
#: order 18 ms) with some margin: the time a refused path is said to need.
PATH_SAMPLE_SECONDS = {"linear": 0.005, "second-order": 0.025}
#: A path's samples are checked and handed on (``on_rows``) in blocks of this many.
PATH_BLOCK = 500


def _duration(seconds: float) -> str:
    """A time as a user reads it: seconds, minutes, hours or days."""
    for unit, size in (("day", 86400.0), ("h", 3600.0), ("min", 60.0)):
        if seconds >= size:
            value = seconds / size
            return f"{value:.2g} {unit}{'s' if unit == 'day' and value >= 2 else ''}"
    return f"{seconds:.2g} s"


def refuse_implausible(state: BatchState, start: int = 0) -> None:
    """Raise :class:`ImplausibleDeflection` for the first implausible pose of ``state``."""
    bad = state.implausible()
    if bad.any():
        from boomkit.pipeline import implausible_error

        i = int(np.flatnonzero(bad)[0])
        raise implausible_error(state, i, start + i)


class _Collect:
    """Fills preallocated arrays of a results dataclass chunk by chunk (no copies at the end).

    Fields called ``q`` or ``q_target`` are the poses themselves, shared, not copied.
    """

    def __init__(self, cls: type[StudyArrays] | type[BatchCompensation], poses: np.ndarray) -> None:
        self.cls = cls
        self.poses = poses
        self.fields: dict[str, Any] = {}

    def add(self, start: int, part: object) -> None:
        n = self.poses.shape[0]
        for name in self.cls.__dataclass_fields__:
            value = getattr(part, name)
            if name in ("q", "q_target") or isinstance(value, str):
                self.fields[name] = self.poses if name in ("q", "q_target") else value
                continue
            if name not in self.fields:
                self.fields[name] = np.empty((n, *value.shape[1:]), dtype=value.dtype)
            self.fields[name][start : start + value.shape[0]] = value  # type: ignore[index]

    def result(self) -> object:
        return self.cls(**self.fields)


class Boom:
    """A boom loaded from URDF: its model and the poses it can be asked for.

    One ``Boom`` may be used from several threads: its Pinocchio models are never
    modified, and each thread gets its own scratch data.

    Args:
        boom_model: the loaded model; :func:`load` reads one from a URDF and makes
            the ``Boom``.

    Raises:
        NotABoomModel: ``boom_model`` is not a loaded model (a path says to use
            :func:`load`).
    """

    def __init__(self, boom_model: BoomModel) -> None:
        if not isinstance(boom_model, BoomModel):
            if isinstance(boom_model, str | os.PathLike):
                raise NotABoomModel(
                    f"Boom() takes a loaded model, not the path {str(boom_model)!r}; "
                    f"use boomkit.load({str(boom_model)!r})"
                )
            raise NotABoomModel(
                "Boom() takes a loaded model (boomkit.load(path) makes the Boom), got "
                f"boom_model={type(boom_model).__name__}"
            )
        self.boom_model = boom_model
        self._engines: dict[tuple[Load, int, str, str], Engine] = {}
        self._lock = threading.Lock()

    def __getstate__(self) -> dict[str, Any]:
        # A Boom travels to other processes (a Dask worker) without its engines, which
        # it builds again there on first use.
        return {"boom_model": self.boom_model}

    def __setstate__(self, state: dict[str, Any]) -> None:
        self.__init__(state["boom_model"])  # type: ignore[misc]

    # -- description -----------------------------------------------------------------
    @property
    def model(self) -> pin.Model:
        """The Pinocchio model as built from the URDF."""
        return self.boom_model.model

    @property
    def urdf_path(self) -> FilePath:
        """The URDF file."""
        return self.boom_model.path

    @property
    def joint_names(self) -> tuple[str, ...]:
        """Names of the joints of q, in order."""
        return self.boom_model.joint_names

    @property
    def flex_links(self) -> tuple[FlexLink, ...]:
        """The links that bend."""
        return self.boom_model.flex_links

    @property
    def default_frame(self) -> str:
        """The endpoint frame used when none is named."""
        return self.boom_model.default_frame

    @property
    def lower(self) -> np.ndarray:
        """Lower joint limits in [rad] ([m] for prismatic joints), (nv,)."""
        return self.boom_model.lower

    @property
    def upper(self) -> np.ndarray:
        """Upper joint limits, (nv,)."""
        return self.boom_model.upper

    def link_mass(self, name: str) -> float:
        """URDF mass of link ``name`` in [kg] (0 when it has no inertial).

        Raises:
            LinkNotFound: no link of that name.
        """
        names = self.boom_model.link_names
        if not isinstance(name, str):
            raise ArgumentError("name", name, "a link's name (a str)", "Boom.link_mass")
        if name not in names:
            raise LinkNotFound(name, names)
        return self.boom_model.link_mass(name)

    @property
    def total_mass(self) -> float:
        """Total URDF mass in [kg]."""
        return float(sum(self.link_mass(n) for n in self.boom_model.link_names))

    # -- evaluation ------------------------------------------------------------------
    def check_q(self, q: object, allow_outside_limits: bool = False) -> np.ndarray:
        """Validate joint values and return them as a float array.

        Args:
            q: one value per joint of :attr:`joint_names`, [rad] or [m].
            allow_outside_limits: accept values outside the joint ranges.

        Raises:
            PoseError: wrong count, NaN or infinite values.
            JointLimitError: a value outside its joint's range.
        """
        arguments.flag(allow_outside_limits, "allow_outside_limits", "Boom.check_q")
        try:
            if isinstance(q, str | bytes) or q is None:
                raise TypeError
            arr = np.asarray(q, dtype=float).reshape(-1)
        except (TypeError, ValueError, OverflowError):
            shown = " ".join(repr(q).split())
            shown = shown if len(shown) <= 60 else shown[:57] + "..."
            raise PoseError(
                f"joint values must be numbers, one per joint ({', '.join(self.joint_names)}) "
                f"[rad], got {shown}"
            ) from None
        n = len(self.joint_names)
        if arr.shape != (n,):
            raise PoseError(
                f"expected {n} joint values ({', '.join(self.joint_names)}), got {arr.size}"
            )
        # Python floats: a control loop calls this every cycle, and numpy's scalars cost
        # several times more to compare.
        values = arr.tolist()
        if not all(map(math.isfinite, values)):
            bad = [name for name, v in zip(self.joint_names, values, strict=True)
                   if not math.isfinite(v)]  # fmt: skip
            raise PoseError(
                f"joint value of {', '.join(bad)} is not a finite number; give every joint a "
                "finite angle"
            )
        if not allow_outside_limits:
            for i, (v, lo, hi) in enumerate(zip(values, *self._ranges(), strict=True)):
                if v < lo or v > hi:
                    raise JointLimitError(
                        self.joint_names[i], v, float(self.lower[i]), float(self.upper[i])
                    )
        return arr

    def _ranges(self) -> tuple[list[float], list[float]]:
        """The joint ranges with their slack (:data:`LIMIT_SLACK`), as Python floats."""
        ranges = self.__dict__.get("_ranges_cache")
        if ranges is None:
            ranges = ((self.lower - LIMIT_SLACK).tolist(), (self.upper + LIMIT_SLACK).tolist())
            self.__dict__["_ranges_cache"] = ranges
        return ranges

    def check_poses(self, q: object, allow_outside_limits: bool = False) -> np.ndarray:
        """Validate an (n, nv) array of joint values and return it as floats.

        Raises:
            PoseError: wrong shape, NaN or infinite values (the first bad pose named).
            JointLimitError: a value outside its joint's range (the first one).
        """
        arguments.flag(allow_outside_limits, "allow_outside_limits", "Boom.check_poses")
        try:
            if isinstance(q, str | bytes) or q is None:
                raise TypeError
            arr = np.asarray(q, dtype=float)
        except (TypeError, ValueError, OverflowError):
            raise PoseError(
                f"joint values must be an (n, {len(self.joint_names)}) array of numbers "
                f"[rad], got {type(q).__name__}"
            ) from None
        nv = len(self.joint_names)
        if arr.ndim == 1 and arr.size == nv:
            arr = arr[None]
        if arr.ndim != 2 or arr.shape[1] != nv:
            raise PoseError(
                f"expected poses of {nv} joint values ({', '.join(self.joint_names)}), "
                f"got an array of shape {arr.shape}"
            )
        bad = ~np.isfinite(arr)
        if bad.any():
            row, col = np.argwhere(bad)[0]
            raise PoseError(
                f"pose {row}: joint value of {self.joint_names[col]} is not a finite number; "
                "give every joint a finite angle"
            )
        if not allow_outside_limits:
            outside = (arr < self.lower - LIMIT_SLACK) | (arr > self.upper + LIMIT_SLACK)
            if outside.any():
                row, col = np.argwhere(outside)[0]
                raise JointLimitError(
                    self.joint_names[col],
                    float(arr[row, col]),
                    float(self.lower[col]),
                    float(self.upper[col]),
                )
        return arr

    def engine(
        self,
        load: Load | None = None,
        frame: str | None = None,
        backend: str = "vector",
        theory: str = DEFAULT_THEORY,
    ) -> Engine:
        """The (cached) engine of a load case, the payload hung on ``frame``.

        Args:
            load: the load case; URDF masses when ``None``.
            frame: the endpoint frame; :attr:`default_frame` when ``None``.
            backend: ``vector`` (the compiled kinematics across poses: every study and
                every single pose) or ``pinocchio`` (Pinocchio pose by pose: the
                reference the tests hold the other to).
            theory: ``linear`` (first order) or ``second-order`` (equilibrium on the
                bent boom); see :class:`~boomkit.deflection.Engine`.
        """
        self._check_case("Boom.engine", load, frame, theory)
        backend = arguments.choice(backend, "backend", ("vector", "pinocchio"), "Boom.engine")
        load = load or _NO_LOAD
        frame_id = self.boom_model.frame_id(frame or self.default_frame)
        key = (load, frame_id, backend, theory)
        engine = self._engines.get(key)
        if engine is None:
            with self._lock:
                engine = self._engines.get(key)
                if engine is None:
                    engine = Engine(self.boom_model, load, frame_id, backend, theory)
                    self._engines[key] = engine
        return engine

    def _check_case(self, where: str, load: object, frame: object, theory: object) -> None:
        """Check the arguments every evaluation takes: the load case, frame and theory.

        Raises:
            ArgumentError: one of the wrong type, or an unknown theory.
            FrameNotFound: no such frame.
        """
        arguments.load_case(load, where)
        if arguments.frame(frame, where) is not None:
            self.boom_model.frame_id(str(frame))
        arguments.theory(theory, where)

    def _check_flags(self, where: str, **flags: object) -> None:
        for key, value in flags.items():
            arguments.flag(value, key, where)

    def pose(
        self,
        q: object,
        load: Load | None = None,
        frame: str | None = None,
        allow_outside_limits: bool = False,
        theory: str = DEFAULT_THEORY,
        allow_large_deflection: bool = False,
    ) -> PoseState:
        """Rigid statics and deflection at one pose: the batch engine's code and numbers.

        Args:
            q: joint values, one per joint of :attr:`joint_names`, in [rad] ([m] for
                prismatic joints).
            load: the load case; URDF masses and no payload when ``None``.
            frame: the endpoint frame; :attr:`default_frame` when ``None``.
            allow_outside_limits: evaluate poses outside the joint ranges.
            theory: ``linear`` or ``second-order``.
            allow_large_deflection: compute a deflection far beyond any boom (a quarter
                of the boom's length) instead of refusing it as a likely unit slip.

        Returns:
            The pose state; its ``warnings`` say where it leaves the theory's accuracy.

        Raises:
            ImplausibleDeflection: see ``allow_large_deflection``.
        """
        self._check_case("Boom.pose", load, frame, theory)
        self._check_flags(
            "Boom.pose",
            allow_outside_limits=allow_outside_limits,
            allow_large_deflection=allow_large_deflection,
        )
        frame = frame or self.default_frame
        q = self.check_q(q, allow_outside_limits)
        engine = self.engine(load, frame, theory=theory)
        state = engine.evaluate(
            q[None], all_frames=True, skip_implausible=not allow_large_deflection
        )
        engine.drive.refuse(state)  # a cylinder at dead centre: one line, this pose
        if not allow_large_deflection:
            refuse_implausible(state)
        return engine.pose_state(state, 0, self.joint_names, frame)

    def compensate(
        self,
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

        The same as :func:`boomkit.compensate` with this boom.

        Args:
            q: target joint values [rad] ([m] for prismatic joints), (nv,).
            method: ``exact``, ``paper`` or ``none``.
            load: the load case; URDF masses when ``None``.
            frame: the endpoint frame; :attr:`default_frame` when ``None``.
            source: where the deflection comes from while computing the command (e.g.
                :class:`boomkit.sensors.SensorSource`); the beam model when ``None``.
            allow_outside_limits: accept a target outside the joint ranges.
            theory: ``linear`` or ``second-order``.
            allow_large_deflection: compensate a deflection far beyond any boom instead
                of refusing it (:class:`~boomkit.ImplausibleDeflection`).
        """
        return compensate(
            self,
            q,
            method,
            load=load,
            frame=frame,
            source=source,
            allow_outside_limits=allow_outside_limits,
            theory=theory,
            allow_large_deflection=allow_large_deflection,
        )

    def compensator(
        self,
        load: Load | None = None,
        frame: str | None = None,
        theory: str = DEFAULT_THEORY,
        method: str = "exact",
        max_steps: int = MAX_ITERATIONS,
        allow_outside_limits: bool = False,
        allow_large_deflection: bool = False,
        warm: bool = True,
    ) -> Compensator:
        """A compensator for a control loop: ``comp(q_desired)`` a cycle.

        Each call returns the :class:`~boomkit.compensator.ControlStep` whose command
        puts the deflected endpoint where the rigid endpoint of ``q_desired`` is
        (:meth:`compensate`'s Newton iteration), warm-started from the last calls'
        corrections.

        Args:
            load: the load case; URDF masses when ``None``.
            frame: the endpoint frame; :attr:`default_frame` when ``None``.
            theory: ``linear`` or ``second-order``.
            method: ``exact`` (Newton) or ``paper`` (the paper's one-shot correction).
            max_steps: the most Newton steps a call takes.
            allow_outside_limits: accept desired joints outside their ranges.
            allow_large_deflection: as :meth:`compensate`.
            warm: start each call from the last answer (see
                :class:`~boomkit.compensator.Compensator`); ``False``: from
                ``q_desired``, as :meth:`compensate` does.
        """
        from boomkit.compensator import Compensator  # with the solvers, on first use

        self._check_case("Boom.compensator", load, frame, theory)
        return Compensator(
            self, load, frame, theory, method, max_steps, allow_outside_limits,
            allow_large_deflection, warm,
        )  # fmt: skip

    def target_compensator(
        self,
        load: Load | None = None,
        frame: str | None = None,
        theory: str = DEFAULT_THEORY,
        weights: object = None,
        q_from: object = None,
        allow_large_deflection: bool = False,
    ) -> TargetCompensator:
        """A compensator of Cartesian targets for a control loop: ``tc(xyz, pitch)`` a cycle.

        The first call solves as :meth:`reach` (from ``q_from``), every later one as
        :meth:`path`'s next sample (from the previous command, nearest to it).

        Args:
            load: the load case; URDF masses when ``None``.
            frame: the endpoint frame; :attr:`default_frame` when ``None``.
            theory: ``linear`` or ``second-order``.
            weights: wᵢ > 0 per joint (see :meth:`reach`).
            q_from: the first call's reference pose; the middle of the ranges when ``None``.
            allow_large_deflection: as :meth:`reach`.
        """
        from boomkit.compensator import TargetCompensator  # with the solvers, on first use

        return TargetCompensator(self, load, frame, theory, weights, q_from, allow_large_deflection)

    def section_frames(
        self, state: PoseState, link: str, x: object, deflected: bool = True
    ) -> np.ndarray:
        """Placements of the sections of a flexible link at ``state``, in the base frame.

        Args:
            state: a pose state.
            link: the flexible link's name.
            x: positions along the undeformed span in [m], (n,).
            deflected: the bent sections, or the rigid ones.

        Returns:
            (n, 4, 4) placements whose origin is on the centreline and whose axes are
            the section's beam axes (x along the tangent).
        """
        where = "Boom.section_frames"
        if not isinstance(state, PoseState):
            raise ArgumentError("state", state, "a PoseState (what Boom.pose returns)", where)
        flexible = [f.name for f in self.flex_links]
        arguments.choice(link, "link", flexible, where)
        if link not in [i.name for i in state.links]:
            raise ArgumentError("link", link, "a flexible link of the state's boom", where)
        arguments.flag(deflected, "deflected", where)
        # One position, or several along the span.
        xs = arguments.array([x] if isinstance(x, Real) else x, "x", where, (None,), "m")
        item = state.link(link)
        flex = next(f for f in self.flex_links if f.name == link)
        out = np.tile(np.eye(4), (xs.size, 1, 1))
        if deflected:
            sections = response(item.stiffness, item.load, xs)
            oMj = state.oMi_deflected[item.joint_id]
            jMs = section_placements(
                flex.axis[None],
                xs[None],
                (sections.displacement @ flex.jRb.T)[None],
                (sections.rotation @ flex.jRb.T)[None],
            )[0]
            out[:, :3, :3] = jMs[:, :3, :3] @ flex.jRb
            out[:, :3, 3] = (
                np.einsum("kij,kj->ki", jMs[:, :3, :3], xs[:, None] * flex.axis) + jMs[:, :3, 3]
            )
        else:
            oMj = state.oMi_rigid[item.joint_id]
            out[:, :3, :3] = flex.jRb
            out[:, :3, 3] = xs[:, None] * flex.axis
        return oMj @ out

    def centreline(self, state: PoseState, link: str, x: object) -> tuple[np.ndarray, np.ndarray]:
        """Deflected centreline of a flexible link at ``state``, in the base frame.

        Args:
            state: a pose state.
            link: the flexible link's name.
            x: positions along the undeformed span in [m], (n,).

        Returns:
            Points [m] and unit tangents, both (n, 3).
        """
        frames = self.section_frames(state, link, x)
        return frames[:, :3, 3].copy(), frames[:, :3, 0].copy()

    def study(
        self,
        q: object,
        load: Load | None = None,
        methods: Sequence[str] = ("exact",),
        frame: str | None = None,
        allow_outside_limits: bool = False,
        sensor_fractions: Sequence[float] = (),
        chunk: int = STUDY_CHUNK,
        theory: str = DEFAULT_THEORY,
        allow_large_deflection: bool = False,
        client: Any = None,
        utilisation: bool = False,
    ) -> tuple[StudyArrays, dict[str, BatchCompensation]]:
        """Many poses at once: deflection and compensation of an (n, nv) array [rad].

        Evaluated in chunks of ``chunk`` poses on the vectorised backend — the chunks of
        ``boomkit study`` (:func:`boomkit.pipeline.compute_chunk`), so its rows hold the
        same numbers — and memory stays bounded whatever n is; the results are returned
        as arrays, one row per pose of ``q``, in its order. With a
        ``distributed.Client``, the chunks are computed on its Dask cluster (the boom
        sent to every worker once, poses and results chunk by chunk); the numbers are
        the same to the last digit.

        An implausible pose (a deflection beyond a quarter of the boom's length, or a
        link's own tip rotation beyond 0.3 rad: likely a unit slip) is an error here,
        as a pose outside the joint limits is: the result answers every pose asked, in
        order. (``boomkit study`` and :func:`boomkit.study.run_study` leave such poses
        out of their rows and count them, as they do poses outside the limits.) A pose
        a cylinder cannot hold (at its dead centre, or where it cannot reach the length
        its force needs) is not: no input is wrong there, only the boom. It keeps its
        row, flagged in :attr:`StudyArrays.refused`, with placeholder numbers (finite,
        no compensation), while :meth:`pose` refuses it naming the joint.

        With ``utilisation``, every link's largest stress over its yield strength is
        computed too (:attr:`StudyArrays.utilisation`, NaN for a link without ``W`` or
        ``f_y``); without, it is not paid for and NaN.

        Raises:
            PoseError, JointLimitError: as :meth:`check_poses`.
            ImplausibleDeflection: naming the first implausible pose (its index in
                ``q``), unless ``allow_large_deflection``.

        Returns:
            The per-pose numbers, and each method's batched compensation.
        """
        from boomkit.pipeline import BoomChunks, Plan, StudyArrays, chunk_results, chunks

        where = "Boom.study"
        self._check_case(where, load, frame, theory)
        self._check_flags(
            where,
            allow_outside_limits=allow_outside_limits,
            allow_large_deflection=allow_large_deflection,
            utilisation=utilisation,
        )
        methods = arguments.names(methods, "methods", where, METHODS)
        fractions = arguments.array(
            sensor_fractions, "sensor_fractions", where, (None,), "fraction of the span"
        )
        chunk = arguments.count(chunk, "chunk", where)
        client = arguments.scheduler(client, where)
        plan = Plan(
            loads=(load or _NO_LOAD,),
            methods=tuple(methods),
            frame=frame,
            fractions=tuple(float(f) for f in fractions),
            theory=theory,
            allow_large_deflection=allow_large_deflection,
            keep=True,
            utilisation=bool(utilisation),
        )
        poses = self.check_poses(q, allow_outside_limits)
        if poses.shape[0] == 0:
            return self._empty_study(plan)
        states = _Collect(StudyArrays, poses)
        comps = {m: _Collect(BatchCompensation, poses) for m in plan.methods}
        parts = chunk_results(BoomChunks(self, plan), chunks(poses, 1, chunk), scheduler=client)
        try:
            for part in parts:
                if part.refusal is not None:
                    raise part.refusal
                assert part.arrays is not None and part.compensations is not None
                start = int(part.pose[0])
                states.add(start, part.arrays)
                for m in plan.methods:
                    comps[m].add(start, part.compensations[m])
        finally:
            parts.close()  # a refusal cancels what the cluster still has to do
        result: StudyArrays = states.result()  # type: ignore[assignment]
        return result, {m: c.result() for m, c in comps.items()}  # type: ignore[misc]

    def _empty_study(self, plan: Plan) -> tuple[StudyArrays, dict[str, BatchCompensation]]:
        """The study of no pose: every array with no row, of the shape rows would have.

        Computed as one pose's study (the middle of the ranges, here, whatever it
        deflects) cut to none of its rows.
        """
        from boomkit.pipeline import BoomChunks

        one = replace(plan, allow_large_deflection=True)
        part = BoomChunks(self, one).chunk(0, 0, self.mid_range_pose()[None])
        assert part.arrays is not None and part.compensations is not None

        def empty(result: Any) -> Any:
            return type(result)(
                **{
                    f: value if isinstance(value, str) else value[:0]
                    for f, value in ((f, getattr(result, f)) for f in result.__dataclass_fields__)
                }
            )

        return empty(part.arrays), {m: empty(c) for m, c in part.compensations.items()}

    def _check_target(self, target: object, pitch: object, count: int | None) -> tuple:
        """Targets (n, 3) [m] and pitches (n,) [rad] or ``None``, checked."""
        try:
            if any(isinstance(v, str | bytes) for v in (target, pitch)):
                raise TypeError
            points = np.asarray(target, dtype=float)
            pitches = None if pitch is None else np.asarray(pitch, dtype=float).reshape(-1)
        except (TypeError, ValueError, OverflowError):
            raise PoseError("targets and pitches must be numbers [m], [rad]") from None
        points = points.reshape(1, -1) if points.ndim == 1 else points
        if points.ndim != 2 or points.shape[1] != 3 or (count and points.shape[0] < count):
            raise PoseError(f"a target is three coordinates x, y, z [m]; got shape {points.shape}")
        if not np.isfinite(points).all():
            raise PoseError("target coordinates must be finite numbers [m]")
        if np.abs(points).max() > MAX_TARGET:
            raise PoseError(
                f"a target coordinate of {np.abs(points).max():.4g} m is beyond any boom "
                f"(at most {MAX_TARGET:g} m): millimetres where metres are meant?"
            )
        if pitches is not None:
            if pitches.size == 1:
                pitches = np.repeat(pitches, points.shape[0])
            if pitches.size != points.shape[0] or not np.isfinite(pitches).all():
                raise PoseError("give one finite pitch [rad] per target")
            if np.any(np.abs(pitches) > math.pi / 2):
                raise PoseError(
                    "a pitch is an inclination from the horizontal, within ±90° (±π/2 rad); "
                    f"got {math.degrees(float(np.abs(pitches).max())):.4g}°"
                )
        return points, pitches

    def _check_movable(self, frame: str | None) -> None:
        """Refuse a boom without joints, or an endpoint frame no joint moves.

        Raises:
            PoseError: nothing would move towards a target.
        """
        name = frame or self.default_frame
        if not self.joint_names:
            raise PoseError(
                f"{self.urdf_path.name} has no moving joints: no joint values put its frame "
                f"'{name}' on a target; give a boom's URDF with its joints"
            )
        if self.model.frames[self.boom_model.frame_id(name)].parentJoint == 0:
            raise PoseError(
                f"frame '{name}' is fixed to the base: no joint moves it to a target; give "
                f"--frame (frame=) a frame the boom carries, such as '{self.default_frame}'"
            )

    def _check_weights(self, weights: object) -> np.ndarray | None:
        if weights is None:
            return None
        try:
            if isinstance(weights, str | bytes):
                raise TypeError
            w = np.asarray(weights, dtype=float).reshape(-1)
        except (TypeError, ValueError, OverflowError):
            w = np.zeros(0)
        if w.size != len(self.joint_names) or not np.all(np.isfinite(w)) or np.any(w <= 0):
            raise PoseError(
                f"weights must be {len(self.joint_names)} finite numbers > 0, one per joint"
            )
        return w

    def reach(
        self,
        target: object,
        pitch: float | None = None,
        q_from: object = None,
        load: Load | None = None,
        frame: str | None = None,
        theory: str = DEFAULT_THEORY,
        weights: object = None,
        allow_large_deflection: bool = False,
        progress: Callable[[int, int], None] | None = None,
    ) -> Reach:
        """Joint commands whose deflected endpoint is on ``target``, within the ranges.

        Redundancy is resolved by a stated rule: with ``pitch``, the last link's
        inclination is a task too; the joints the tasks leave free are those nearest
        ``q_from`` in the weighted norm Σ wᵢ (qᵢ − q_fromᵢ)² (see :mod:`boomkit.targets`).

        Args:
            target: endpoint target, base frame [m], (3,).
            pitch: the last link's inclination above the horizontal [rad], or none.
            q_from: the reference pose [rad]; the middle of every range when ``None``.
            load: the load case.
            frame: the endpoint frame; :attr:`default_frame` when ``None``.
            theory: ``linear`` or ``second-order``.
            weights: wᵢ > 0 per joint; 1/rangeᵢ² when ``None``.
            allow_large_deflection: solve for a boom that bends beyond a quarter of its
                length instead of refusing it as a likely unit slip.
            progress: ``progress(done, planned)`` as the solver's starts are done (see
                :func:`boomkit.targets.reach_batch`).

        Raises:
            UnreachableTarget: no pose within the ranges meets the task; it names the
                nearest reachable point and its distance.
            ImplausibleDeflection: see ``allow_large_deflection``.
        """
        from boomkit.targets import Reach, reach_batch

        self._check_case("Boom.reach", load, frame, theory)
        self._check_flags("Boom.reach", allow_large_deflection=allow_large_deflection)
        points, pitches = self._check_target(target, pitch, None)
        if points.shape[0] != 1:
            raise PoseError(f"reach takes one target; got {points.shape[0]} (see path)")
        self._check_movable(frame)
        ref = self.mid_range_pose() if q_from is None else self.check_q(q_from)
        w = self._check_weights(weights)
        engine = self.engine(load, frame, theory=theory)
        origin = engine.evaluate(ref[None])
        engine.drive.refuse(origin)
        if not allow_large_deflection:
            refuse_implausible(origin)
        bent, rigid = reach_batch(engine, points, pitches, ref, w, progress=progress)
        # Said before any "out of reach", whose nearest point would mean nothing.
        reached = engine.evaluate(bent.q)
        engine.drive.refuse(reached)
        if not allow_large_deflection:
            refuse_implausible(reached)
        if not bent.met[0]:
            raise UnreachableTarget(
                points[0], bent.endpoint[0], float(bent.position_error[0]),
                float(bent.pitch_error[0]),
            )  # fmt: skip
        # Only its deflected endpoint is read: the chain, not a whole state.
        at_rigid = engine.deflected_endpoint(engine.evaluation(rigid.q))[0][0]
        return Reach(
            joint_names=self.joint_names,
            theory=engine.theory,
            target=points[0],
            pitch_target=None if pitches is None else float(pitches[0]),
            q_from=ref,
            q_command=bent.q[0],
            endpoint_deflected=bent.endpoint[0],
            pitch=float(bent.pitch[0]),
            limited=tuple(
                n for n, hit in zip(self.joint_names, bent.at_limit[0], strict=True) if hit
            ),
            rigid_q=rigid.q[0],
            rigid_reaches=bool(rigid.met[0]),
            rigid_endpoint_deflected=at_rigid,
        )

    def mid_range_pose(self) -> np.ndarray:
        """The default reference pose of :meth:`reach`: the middle of every range [rad]."""
        from boomkit.targets import mid_range

        return mid_range(self.lower, self.upper)

    def path(
        self,
        waypoints: object,
        step: float = 0.1,
        pitch: object = None,
        q_from: object = None,
        load: Load | None = None,
        frame: str | None = None,
        theory: str = DEFAULT_THEORY,
        weights: object = None,
        max_joint_step: float = math.radians(5.0),
        allow_large_deflection: bool = False,
        max_samples: int = MAX_PATH_SAMPLES,
        on_rows: Callable[[Trajectory, int, np.ndarray | None], None] | None = None,
        progress: Callable[[int, int], None] | None = None,
    ) -> Trajectory:
        """A continuous joint trajectory whose deflected endpoint follows a polyline.

        The polyline is sampled every ``step`` (its vertices kept); the first sample is
        reached as :meth:`reach` does, each later one from the previous sample's answer
        and nearest to it, so the trajectory stays on one branch. A sample that cannot
        be met stops the path: the result holds the samples done and says why.

        Args:
            waypoints: the polyline [m], (m, 3).
            step: the largest distance between samples [m].
            pitch: one pitch per waypoint [rad] (m,) or one for all, or none.
            q_from: the first sample's reference pose; the middle of the ranges when ``None``.
            load: the load case.
            frame: the endpoint frame; :attr:`default_frame` when ``None``.
            theory: ``linear`` or ``second-order``.
            weights: wᵢ > 0 per joint (see :meth:`reach`).
            max_joint_step: the largest change of a joint between samples [rad]; more
                stops the path (a branch change or a singular pose).
            allow_large_deflection: as :meth:`reach`.
            max_samples: refuse a path of more samples than this (the waypoints
                included), counted before any work.
            on_rows: told of the samples as they are done, in blocks of
                :data:`PATH_BLOCK` (checked as the whole path is): ``on_rows(block,
                first, previous)``, ``first`` the number of the block's first sample and
                ``previous`` the command before it (``None`` for the first block).
            progress: ``progress(done, planned)`` after every sample.

        Raises:
            PoseError: more samples than ``max_samples``, or a bad argument.
            ImplausibleDeflection: see ``allow_large_deflection``.
        """
        from boomkit.targets import Trajectory, count_samples, follow, sample_polyline, stack

        where = "Boom.path"
        self._check_case(where, load, frame, theory)
        self._check_flags(where, allow_large_deflection=allow_large_deflection)
        points, pitches = self._check_target(waypoints, pitch, 1)
        for key, value in (("step", step), ("max_joint_step", max_joint_step)):
            if not isinstance(value, Real) or isinstance(value, bool):
                raise ArgumentError(key, value, "a number > 0", where)
        if not (math.isfinite(step) and step > 0):
            raise PoseError(f"the path's step must be a length > 0 [m], got {step!r}")
        if not (math.isfinite(max_joint_step) and max_joint_step > 0):
            raise PoseError(f"max_joint_step must be an angle > 0 [rad], got {max_joint_step!r}")
        if isinstance(max_samples, bool) or not isinstance(max_samples, int) or max_samples < 1:
            raise PoseError(f"max_samples must be a whole number ≥ 1, got {max_samples!r}")
        count = count_samples(points, step)
        if count > max_samples:
            length = float(np.linalg.norm(np.diff(points, axis=0), axis=1).sum())
            rate = PATH_SAMPLE_SECONDS.get(theory, PATH_SAMPLE_SECONDS["second-order"])
            raise PoseError(
                f"a {length:.4g} m path of {points.shape[0]:,} waypoints sampled every "
                f"{step:g} m makes {count:,.0f} samples (about {_duration(count * rate)} at "
                f"{rate * 1000:g} ms a sample in {theory} statics), more than the "
                f"{max_samples:,} taken at once; take a longer step or fewer waypoints, or "
                "raise max_samples (--max-samples)"
            )
        self._check_movable(frame)
        ref = self.mid_range_pose() if q_from is None else self.check_q(q_from)
        w = self._check_weights(weights)
        s, samples, sample_pitch = sample_polyline(points, step, pitches)
        planned = samples.shape[0]
        engine = self.engine(load, frame, theory=theory)
        origin = engine.evaluate(ref[None])
        engine.drive.refuse(origin)
        if not allow_large_deflection:
            refuse_implausible(origin)  # a unit slip, as in pose
        done: list[Trajectory] = []
        waiting: list[tuple[Solution, Solution]] = []

        def flush() -> None:
            # The samples waiting, checked and evaluated at their rigid answers at once.
            if not waiting:
                return
            first = sum(t.q.shape[0] for t in done)
            bent, rigid = stack([b for b, _ in waiting]), stack([r for _, r in waiting])
            waiting.clear()
            reached = engine.evaluate(bent.q)
            engine.drive.refuse(reached, first)
            if not allow_large_deflection:
                refuse_implausible(reached, first)
            k = slice(first, first + bent.q.shape[0])
            block = Trajectory(
                joint_names=self.joint_names,
                theory=engine.theory,
                s=s[k],
                target=samples[k],
                pitch_target=None if sample_pitch is None else sample_pitch[k],
                q=bent.q,
                endpoint=bent.endpoint,
                rigid_q=rigid.q,
                rigid_endpoint_deflected=engine.deflected_endpoint(engine.evaluation(rigid.q))[0],
                planned=planned,
                load=load or _NO_LOAD,
                boom=str(self.model.name),
            )
            if on_rows is not None:
                on_rows(block, first, done[-1].q[-1] if done else None)
            done.append(block)

        def on_sample(k: int, bent: Solution, rigid: Solution) -> None:
            waiting.append((bent, rigid))
            if progress is not None:
                progress(k + 1, planned)
            if len(waiting) >= PATH_BLOCK:
                flush()

        _, _, stopped = follow(
            engine, samples, sample_pitch, ref, w, max_joint_step, on_sample=on_sample
        )
        flush()
        k = sum(t.q.shape[0] for t in done)
        nv = len(self.joint_names)

        def joined(name: str, shape: tuple[int, ...]) -> np.ndarray:
            return np.concatenate([getattr(t, name) for t in done]) if done else np.zeros(shape)

        return Trajectory(
            joint_names=self.joint_names,
            theory=engine.theory,
            s=s[:k],
            target=samples[:k],
            pitch_target=None if sample_pitch is None else sample_pitch[:k],
            q=joined("q", (0, nv)),
            endpoint=joined("endpoint", (0, 3)),
            rigid_q=joined("rigid_q", (0, nv)),
            rigid_endpoint_deflected=joined("rigid_endpoint_deflected", (0, 3)),
            planned=planned,
            stopped=stopped,
            load=load or _NO_LOAD,
            boom=str(self.model.name),
        )

    def worst(
        self,
        of: str = "deviation",
        load: Load | None = None,
        frame: str | None = None,
        theory: str = DEFAULT_THEORY,
        samples: int = SAMPLES,
        starts: int = STARTS,
        seed: int = 0,
        allow_large_deflection: bool = False,
        progress: Callable[[int, int], None] | None = None,
    ) -> Worst:
        """The largest value of a quantity over the joint ranges, found by a search.

        A quasi-random sample of the ranges, then a bounded local refinement from its
        best few poses, both through the engine's batch path (see :mod:`boomkit.worst`):
        the answer is never below the sample's best, and the same ``seed`` gives the
        same answer.

        Args:
            of: ``deviation`` (of the endpoint, [m]), ``residual:METHOD`` (of the
                ``paper`` or ``exact`` compensation, [m]), ``torque:JOINT`` (the
                joint's holding torque magnitude, [N·m]; [N] if prismatic), a joint named
                by its name or ``qK``, or ``utilisation:LINK`` (the link's largest
                stress over its ``f_y``, :mod:`boomkit.stress`; its ``<beam>`` gives
                ``W`` and ``f_y``).
            load: the load case; URDF masses when ``None``.
            frame: the endpoint frame; :attr:`default_frame` when ``None``.
            theory: ``linear`` or ``second-order``.
            samples: quasi-random poses of the sample.
            starts: best poses of the sample refined.
            seed: the sample's seed.
            allow_large_deflection: search among poses that deflect beyond a quarter of
                the boom's length instead of refusing them as a likely unit slip.
            progress: ``progress(iteration, max_iterations)`` after every iteration.

        Returns:
            The worst value, its pose, and how it was found.

        Raises:
            QuantityError: ``of`` names no quantity (the valid ones named), or the
                utilisation of a link without ``W`` or ``f_y`` (saying which).
            ImplausibleDeflection: see ``allow_large_deflection``.
        """
        from boomkit.worst import quantity, search

        where = "Boom.worst"
        self._check_case(where, load, frame, theory)
        self._check_flags(where, allow_large_deflection=allow_large_deflection)
        arguments.name(of, "of", where)
        samples = arguments.count(samples, "samples", where)
        if samples > MAX_SAMPLES:
            raise ArgumentError("samples", samples, f"at most {MAX_SAMPLES:,}", where)
        starts = arguments.count(starts, "starts", where)
        seed = arguments.count(seed, "seed", where, minimum=0)
        what = quantity(self, of)
        engine = self.engine(load, frame, theory=theory)
        (found,) = search(
            engine, [what], self.joint_names, samples, starts, seed,
            allow_large_deflection=allow_large_deflection, progress=progress,
        )  # fmt: skip
        return found

    def describe(self) -> BoomInfo:
        """What ``boomkit info`` shows: the joints, the links and their beams (SI units)."""
        from boomkit.info import describe

        return describe(self)

    def __repr__(self) -> str:
        return (
            f"Boom({str(self.urdf_path)!r}, joints={list(self.joint_names)}, "
            f"flexible={[f.name for f in self.flex_links]})"
        )


def __getattr__(name: str) -> Any:
    # StudyArrays is the pipeline's: exported here, loaded on first use (see the imports).
    if name == "StudyArrays":
        from boomkit.pipeline import StudyArrays

        return StudyArrays
    raise AttributeError(f"module 'boomkit.boom' has no attribute '{name}'")


def load(path: str | FilePath, beams: str | FilePath | None = None) -> Boom:
    """Load a boom from a URDF file.

    Args:
        path: the URDF file; flexible links carry a ``<beam>`` element.
        beams: optional TOML side file with beam properties keyed by link name.

    Returns:
        The boom.
    """
    return Boom(load_model(path, beams))
