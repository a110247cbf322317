"""Pose studies: grids and random sets of poses × load cases, streamed to CSV.

A study is a list of poses (a grid of joint values, or random poses within the joint
ranges) times a list of load cases (densities × payloads), evaluated by the batched
kernel in chunks; every chunk's rows are written as soon as they are computed, so a
study of millions of poses runs in constant memory. With several worker processes the
chunks are computed in parallel and written in order, so the rows are the same as with
one.
"""

from __future__ import annotations

import contextlib
import csv
import io
import itertools
import math
import os
import re
import signal
import stat
import tempfile
import threading
from collections.abc import Generator, Iterator, Sequence
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import IO, Any, Protocol, runtime_checkable

import numpy as np

from boomkit.boom import Boom, load
from boomkit.cluster import CHUNKS_PER_TASK, connect, ordered_map
from boomkit.compensation import METHODS, compensate_batch
from boomkit.errors import BoomkitError
from boomkit.extras import need
from boomkit.files import read_text
from boomkit.model import Load
from boomkit.numbers import decimal
from boomkit.sensors import Inclinometers, fit_coefficients, fit_dtheta, inclinations
from boomkit.states import DEFAULT_THEORY, THEORIES

__all__ = [
    "PAPER_DENSITIES",
    "PAPER_GRID",
    "PAPER_ORIENTATIONS",
    "GridError",
    "Study",
    "parse_grid",
    "random_poses",
    "run_study",
]

#: The paper's 216-pose grid (section 4.1.1), in degrees; θ0 = 0.
PAPER_GRID = {
    1: [5, 21, 37, 53, 69, 85],
    2: [-175, -141, -107, -73, -39, -5],
    3: [-175, -133, -91, -49, -7, 35],
}
#: The six orientations (θ1, θ2, θ3) of the paper's Table 2, in degrees; θ0 = 0.
PAPER_ORIENTATIONS = [
    (5, -5, 35),
    (37, -5, 35),
    (53, -5, 35),
    (53, -73, -49),
    (69, -73, -49),
    (85, -73, -49),
]
#: The six equivalent densities of the paper's Table 3 [kg/m³].
PAPER_DENSITIES = [7000, 8272, 11116, 13959, 16803, 19646]
#: Numbers smaller than this are written as 0 in a study's CSV [SI].
ZERO = 1e-12
#: Poses × load cases a study takes unless told otherwise (--max-poses): about
#: 40 bytes each in flight, minutes of work at the measured rates.
MAX_POSES = 20_000_000
#: Poses per chunk: large enough for numpy to pay off, small enough to stream.
CHUNK = 1000


class GridError(BoomkitError):
    """A grid specification is malformed."""

    def __init__(self, part: str, reason: str) -> None:
        self.part = part
        super().__init__(
            f"grid part '{part}': {reason}; write JOINT=START:STOP:STEP (degrees, inclusive) "
            "or JOINT=A|B|C, parts separated by commas, e.g. j1=0:90:5,j3=-49|35"
        )


def _number(part: str, text: str) -> float:
    try:
        value = decimal(text)
    except ValueError:
        raise GridError(part, f"'{text}' is not a number") from None
    if not math.isfinite(value):
        raise GridError(part, f"'{text}' is not a finite number")
    return value


def _too_many(count: float, limit: int, what: str) -> None:
    if count > limit:
        raise BoomkitError(
            f"{what} makes {count:.4g} poses, more than the {limit:,} taken at once; coarsen "
            "it, or raise --max-poses"
        )


def parse_grid(spec: str, boom: Boom, max_poses: int = MAX_POSES) -> np.ndarray:
    """Poses of a grid specification, in [rad], (n, nv); joints not named stay at 0.

    ``paper`` is the paper's grid. Otherwise ``JOINT=START:STOP:STEP`` (inclusive) or
    ``JOINT=A|B|C`` parts, comma-separated, in degrees; a joint is named by its name or
    its index in q (``q1``).

    Raises:
        GridError: a malformed part.
        BoomkitError: more than ``max_poses`` poses (counted before any is made).
    """
    names = list(boom.joint_names)
    if spec.strip() == "paper":
        if len(names) != 4:
            raise GridError("paper", f"the paper's grid needs 4 joints, the boom has {len(names)}")
        axes = {k: np.radians(v) for k, v in PAPER_GRID.items()}
    else:
        axes = {}
        for part in [p.strip() for p in spec.split(",") if p.strip()]:
            if "=" not in part:
                raise GridError(part, "missing '='")
            key, _, values = part.partition("=")
            key = key.strip()
            if key in names:
                index = names.index(key)
            elif re.fullmatch(r"q\d+", key) and int(key[1:]) < len(names):
                index = int(key[1:])
            else:
                raise GridError(part, f"unknown joint '{key}'; joints are {', '.join(names)}")
            if index in axes:
                raise GridError(part, f"joint '{key}' is named twice")
            if ":" in values:
                bits = values.split(":")
                if len(bits) != 3:
                    raise GridError(part, "a range needs START:STOP:STEP")
                start, stop, step = (_number(part, b) for b in bits)
                if step <= 0:
                    raise GridError(part, f"step must be > 0, got {step:g}")
                if stop < start:
                    raise GridError(part, f"stop {stop:g} is before start {start:g}")
                steps = math.floor((stop - start) / step + 1e-9) + 1
                _too_many(steps, max_poses, f"--grid part '{part}'")
                grid = start + step * np.arange(int(steps))
            else:
                grid = np.array([_number(part, v) for v in values.split("|")])
            axes[index] = np.radians(grid)
        if not axes:
            raise GridError(spec, "no joint given")
    columns = [axes.get(k, np.zeros(1)) for k in range(len(names))]
    _too_many(math.prod(c.size for c in columns), max_poses, f"--grid '{spec}'")
    mesh = np.meshgrid(*columns, indexing="ij")
    return np.stack([m.reshape(-1) for m in mesh], axis=1)


def random_poses(boom: Boom, count: int, seed: int, max_poses: int = MAX_POSES) -> np.ndarray:
    """``count`` poses drawn uniformly within the joint ranges ([−π, π] where unbounded)."""
    if count < 1:
        raise BoomkitError(f"--random needs a count ≥ 1, got {count}")
    _too_many(count, max_poses, f"--random {count}")
    rng = np.random.default_rng(seed)
    low = np.where(np.isfinite(boom.lower), boom.lower, -np.pi)
    high = np.where(np.isfinite(boom.upper), boom.upper, np.pi)
    return rng.uniform(low, high, size=(count, low.size))


@dataclass(frozen=True)
class Study:
    """What to compute.

    Attributes:
        urdf: the boom URDF.
        beams: optional beam side file.
        loads: the load cases.
        methods: compensation methods, each adding its columns.
        frame: the endpoint frame (the boom's default when ``None``).
        sensors: inclinometer layout for the sensor columns (method ③), or ``None``.
        seed: seed of the sensor noise.
        theory: ``linear`` or ``second-order`` statics.
        allow_large_deflection: keep poses that deflect beyond a quarter of the reach
            (skipped and counted otherwise, as likely unit slips).
    """

    urdf: str
    beams: str | None = None
    loads: tuple[Load, ...] = (Load(),)
    methods: tuple[str, ...] = ("exact",)
    frame: str | None = None
    sensors: Inclinometers | None = None
    seed: int = 0
    theory: str = DEFAULT_THEORY
    allow_large_deflection: bool = False
    urdf_text: str | None = field(default=None, repr=False)
    beams_text: str | None = field(default=None, repr=False)
    _boom: list[Boom] = field(default_factory=list, repr=False, compare=False)

    def __post_init__(self) -> None:
        unknown = [m for m in self.methods if m not in METHODS]
        if unknown:
            raise BoomkitError(f"unknown method(s) {', '.join(unknown)}; use {', '.join(METHODS)}")
        if self.theory not in THEORIES:
            raise BoomkitError(f"unknown theory '{self.theory}'; use {' or '.join(THEORIES)}")

    def __getstate__(self) -> dict:
        # Worker processes load the boom themselves: Pinocchio models do not pickle.
        state = dict(self.__dict__)
        state["_boom"] = []
        return state

    def __setstate__(self, state: dict) -> None:
        self.__dict__.update(state)

    @property
    def boom(self) -> Boom:
        """The boom, loaded once per process (from the text it carries, if it does)."""
        if not self._boom:
            if self.urdf_text is None:
                self._boom.append(load(self.urdf, self.beams))
            else:
                # On another machine the files are not there: the study brought them.
                folder = Path(tempfile.mkdtemp(prefix="boomkit-worker-"))
                urdf = folder / Path(self.urdf).name
                urdf.write_text(self.urdf_text, encoding="utf-8")
                beams = None
                if self.beams_text is not None:
                    beams = folder / Path(self.beams or "beams.toml").name
                    beams.write_text(self.beams_text, encoding="utf-8")
                self._boom.append(load(urdf, beams))
        return self._boom[0]

    def portable(self) -> Study:
        """This study carrying its URDF (and side file) as text, for workers elsewhere."""
        return replace(
            self,
            urdf_text=read_text(self.urdf, "the URDF"),
            beams_text=None if self.beams is None else read_text(self.beams, "the beam file"),
            _boom=[],
        )

    def description(self) -> dict[str, Any]:
        """What the study is, for a results file's metadata (SI units)."""
        import importlib.metadata

        try:
            version = importlib.metadata.version("boomkit")
        except importlib.metadata.PackageNotFoundError:
            version = "unknown"
        return {
            "boomkit": version,
            "urdf": str(self.urdf),
            "beams": self.beams,
            "frame": self.frame or self.boom.default_frame,
            "joints": list(self.boom.joint_names),
            "theory": self.theory,
            "methods": list(self.methods),
            "load_cases": [
                {
                    "density_kg_m3": ld.density,
                    "payload_kg": ld.payload,
                    "line_mass_kg_m": ld.line_mass,
                    "wind_pressure_Pa": ld.wind_pressure,
                    "wind_direction": list(ld.wind_direction),
                    "tip_force_N": list(ld.tip_force),
                    "description": ld.describe(),
                }
                for ld in self.loads
            ],
            "sensors": None
            if self.sensors is None
            else {"fractions": list(self.sensors.fractions), "noise_deg": self.sensors.noise_deg},
            "seed": self.seed,
        }

    def header(self) -> list[str]:
        """CSV column names, units in the names."""
        boom = self.boom
        nv = len(boom.joint_names)
        links = [f.name for f in boom.flex_links]
        cols = ["pose", "density_kg_m3", "payload_kg", "line_mass_kg_m"]
        cols += [f"q{k}_deg" for k in range(nv)]
        cols += [f"rigid_{a}_m" for a in "xyz"] + [f"deflected_{a}_m" for a in "xyz"]
        cols += ["deviation_m"]
        for name in links:
            cols += [f"{name}_w_m", f"{name}_tip_rotation_rad"]
        cols += [f"gravity_tau{k}_Nm" for k in range(nv)]
        cols += [f"static_tau{k}_Nm" for k in range(nv)]
        for m in self.methods:
            cols += [f"{m}_dq{k}_rad" for k in range(nv)]
            cols += [f"{m}_residual_m", f"{m}_iterations", f"{m}_limited"]
        if self.sensors is not None:
            for name in links:
                cols += [f"{name}_model_dtheta_rad", f"{name}_fit_dtheta_rad", f"{name}_fit_error"]
            # The readings themselves, as `calibrate --inclinometers` reads them.
            k = len(self.sensors.fractions)
            cols += [f"{name}_gamma{j}_deg" for name in links for j in range(1, k + 1)]
        if self.theory == "second-order":
            cols += ["second_order_iterations"]
        return cols

    def rows(self, case: int, start: int, q: np.ndarray) -> list[str]:
        """The CSV lines of poses ``q`` (indices from ``start``) under load case ``case``."""
        return self.chunk(case, start, q).lines

    def chunk(self, case: int, start: int, q: np.ndarray) -> Chunk:
        """The CSV lines of poses ``q`` (indices from ``start``) under load case ``case``."""
        boom, load_case = self.boom, self.loads[case]
        fractions = () if self.sensors is None else self.sensors.fractions
        engine = boom.engine(load_case, self.frame, theory=self.theory)
        state = engine.evaluate(
            q, sensor_fractions=fractions, skip_implausible=not self.allow_large_deflection
        )
        index = start + np.arange(q.shape[0])
        refused = 0
        if not self.allow_large_deflection:
            bad = state.implausible()
            refused = int(bad.sum())
            if refused:
                state, q, index = state.select(~bad), q[~bad], index[~bad]
            if not q.shape[0]:
                return Chunk([], 0, refused, 0)
        inaccurate = int(state.inaccurate().sum())
        comps = [compensate_batch(engine, q, m, target=state) for m in self.methods]
        n = q.shape[0]
        density = "" if load_case.density is None else f"{load_case.density:g}"
        fixed = f"{density},{load_case.payload:g},{load_case.line_mass:g}"
        # The paper's w: the link's own tip deflection, sag positive.
        w = -state.tip_displacement[:, :, 1]
        link_cols = np.stack([w, state.tip_rotation], axis=2).reshape(n, -1)
        blocks: list[list[np.ndarray | list[str]]] = [
            [
                np.degrees(q),
                state.endpoint_rigid,
                state.endpoint_deflected,
                state.deviation[:, None],
                link_cols,
                state.gravity_torque,
                state.static_torque,
            ]
        ]
        names = boom.joint_names
        for c in comps:
            clamped = [
                "|".join(n_ for n_, hit in zip(names, row, strict=True) if hit) for row in c.limited
            ]
            blocks.append([c.dq, c.residual[:, None], c.iterations[:, None], clamped])
        if self.sensors is not None:
            model = w / state.spans
            gamma = self._gamma(engine, state, case, start)
            fit = fit_dtheta(fit_coefficients(self.sensors.fractions, gamma))
            with np.errstate(divide="ignore", invalid="ignore"):
                error = (model - fit) / model
            blocks.append([np.stack([model, fit, error], axis=2).reshape(n, -1)])
            blocks.append([np.degrees(gamma).reshape(n, -1)])
        # One format string per row: formatting cell by cell costs more than the physics.
        if self.theory == "second-order":
            blocks.append([np.asarray(state.iterations)[:, None]])
        pieces: list[list[str]] = [[f"{i},{fixed}" for i in index.tolist()]]
        for block in blocks:
            for part in block:
                if isinstance(part, list):
                    pieces.append(part)
                    continue
                ints = np.issubdtype(part.dtype, np.integer)
                if not ints:
                    # Round-off below a picometre or a picoradian is written as 0, so that a
                    # rerun does not flip the sign of 1e-25.
                    part = np.where(np.abs(part) < ZERO, 0.0, part)
                fmt = ",".join(["%d" if ints else "%.10g"] * part.shape[1])
                pieces.append([fmt % tuple(row) for row in part.tolist()])
        held = int(np.any([c.limited.any(axis=1) for c in comps], axis=0).sum()) if comps else 0
        lines = [",".join(cells) for cells in zip(*pieces, strict=True)]
        return Chunk(lines, held, refused, inaccurate)

    def _gamma(self, engine, state, case: int, start: int) -> np.ndarray:
        """Simulated readings relative to each link's reference, with noise [rad], (n, nl, k)."""
        sensors = self.sensors
        assert sensors is not None
        n, nl, k = state.slopes.shape
        errors = np.zeros((n, nl, k + 2))
        errors[..., 1 : k + 1] = np.radians(sensors.bias_deg)
        if sensors.noise_deg > 0:
            # Seeded by chunk position, so that any split into workers gives the same draws.
            rng = np.random.default_rng([self.seed, case, start])
            errors[..., : k + 1] += rng.normal(
                0.0, np.radians(sensors.noise_deg), size=(n, nl, k + 1)
            )
        reference, angles, _ = inclinations(engine, state, errors)
        return angles - reference[..., None]


def chunks(
    poses: np.ndarray, cases: int, size: int = CHUNK
) -> Iterator[tuple[int, int, np.ndarray]]:
    """(case, start, poses) work items, case by case, in order."""
    for case in range(cases):
        for start in range(0, poses.shape[0], size):
            yield case, start, poses[start : start + size]


_WORKER: list[Study] = []


def _init_worker(study: Study) -> None:
    signal.signal(signal.SIGINT, signal.SIG_IGN)  # Ctrl-C is the parent's to handle
    # A worker whose parent is gone (or that the pool ends) leaves quietly: no
    # BrokenPipeError tracebacks on a terminal the user has moved on from.
    signal.signal(signal.SIGPIPE, signal.SIG_DFL)
    signal.signal(signal.SIGTERM, lambda *_: os._exit(0))
    _WORKER[:] = [study]


def _work(item: tuple[int, int, np.ndarray]) -> Chunk:
    return _WORKER[0].chunk(*item)


def _remote_chunk(study: Study, case: int, start: int, q: np.ndarray) -> Chunk:
    """One work item on a Dask worker (the study, scattered once, loads its boom once)."""
    return study.chunk(case, start, q)


def on_cluster(
    study: Study, items: Sequence[tuple[int, int, np.ndarray]], scheduler: Any
) -> Generator[Chunk, None, None]:
    """The chunks of ``items`` computed on a Dask cluster, yielded in order.

    The study (with its URDF as text) goes to every worker once; then poses go out and
    rows come back chunk by chunk (:func:`boomkit.cluster.ordered_map`). Closing the
    iterator (Ctrl-C) cancels what is outstanding.

    Args:
        study: what to compute.
        items: (case, start, poses) work items.
        scheduler: the scheduler's address (``tcp://HOST:PORT``) or a
            ``distributed.Client``.
    """
    distributed = need("distributed")
    own = not isinstance(scheduler, distributed.Client)
    client = connect(scheduler) if own else scheduler
    try:
        yield from ordered_map(
            client, _remote_chunk, study.portable(), items, per_task=CHUNKS_PER_TASK
        )
    finally:
        if own:
            client.close()


@dataclass(frozen=True)
class Chunk:
    """The rows of one work item and what the summary counts of them.

    Attributes:
        lines: the CSV lines.
        clamped: rows where some method clamped a joint.
        refused: poses left out as implausible deflections (likely unit slips).
        inaccurate: rows outside the accuracy of the study's theory.
    """

    lines: list[str]
    clamped: int
    refused: int
    inaccurate: int


@dataclass(frozen=True)
class Summary:
    """How a study went.

    Attributes:
        rows: rows written.
        total: rows planned.
        skipped: poses skipped for being outside the joint limits (per load case).
        limited: rows where some method clamped a joint.
        interrupted: the study was stopped by Ctrl-C.
        seconds: wall time.
        refused: poses left out as implausible deflections (all load cases).
        inaccurate: rows outside the accuracy of the study's theory.
        cut: Ctrl-C came while a chunk was going down a pipe: part of it was written
            beyond ``rows``, and the last line may be cut.
    """

    rows: int
    total: int
    skipped: int
    limited: int
    interrupted: bool
    seconds: float
    refused: int = 0
    inaccurate: int = 0
    cut: bool = False


class _WholeRows:
    """Writes a CSV chunk by chunk so that, whatever fails, it ends after a whole row.

    A full disk mid-chunk would leave half a row: a file is cut back to the end of the
    last chunk written whole, and the error says how many rows it holds.
    """

    def __init__(self, out: IO[str]) -> None:
        self.out = out
        self.regular = False  # only a regular file can be cut back
        with contextlib.suppress(OSError, ValueError, AttributeError):
            self.regular = stat.S_ISREG(os.fstat(out.fileno()).st_mode)
        self.good = out.tell() if self.regular else 0
        self.started = False
        self.cut = False  # a chunk went out in part (a pipe, interrupted)

    def write(self, text: str, rows_so_far: int) -> None:
        try:
            self.out.write(text)
            self.out.flush()
        except BrokenPipeError:
            raise  # the reader went away (`| head`): not a failure to report
        except KeyboardInterrupt:
            # Ctrl-C in the middle of a chunk: a file is cut back to whole rows; what
            # went down a pipe cannot be taken back, and the summary says so.
            if self.regular:
                with contextlib.suppress(OSError, ValueError):
                    self.out.seek(self.good)
                    self.out.truncate()
            else:
                self.cut = True
            raise
        except OSError as exc:
            where = getattr(self.out, "name", "the output")
            if self.regular:
                with contextlib.suppress(OSError, ValueError):
                    self.out.seek(self.good)
                    self.out.truncate()
            if not self.started:
                kept = "nothing was written"
            elif self.regular:
                kept = f"it holds the header and {rows_so_far} whole row(s)"
            else:
                kept = f"after the header and {rows_so_far} row(s)"
            raise StudyWriteError(
                f"{where}: cannot write the CSV ({exc.strerror}); {kept}"
            ) from None
        self.started = True
        if self.regular:
            self.good = self.out.tell()


class StudyWriteError(BoomkitError):
    """The study's output could not be written (a full disk, a closed device)."""


def within_limits(boom: Boom, poses: np.ndarray) -> np.ndarray:
    """Which poses lie within the joint ranges (with the usual slack), (n,) bool."""
    slack = 1e-9
    return np.all((poses >= boom.lower - slack) & (poses <= boom.upper + slack), axis=1)


@runtime_checkable
class RowWriter(Protocol):
    """Where a study's rows go: CSV text, the header first, then chunk by chunk."""

    cut: bool

    def write(self, text: str, rows_so_far: int) -> None:
        """Write the header or a chunk of whole lines."""
        ...


def run_study(
    study: Study,
    poses: np.ndarray,
    out: IO[str] | RowWriter,
    jobs: int = 1,
    progress: bool = False,
    allow_outside_limits: bool = False,
    chunk: int = CHUNK,
    scheduler: Any = None,
) -> Summary:
    """Run a study and write its CSV to ``out`` as rows are computed.

    Args:
        study: what to compute.
        poses: joint values [rad], (n, nv).
        out: text stream for the CSV, or a :class:`RowWriter` (such as
            :class:`boomkit.parquet.ParquetRows`).
        jobs: worker processes (1: this process).
        progress: show a progress bar on stderr.
        allow_outside_limits: keep poses outside the joint ranges instead of skipping them.
        chunk: poses per work item.
        scheduler: a Dask scheduler's address or ``distributed.Client``: the chunks are
            computed on that cluster (``jobs`` is then not used); the rows are the same.

    Returns:
        The summary; on Ctrl-C the rows written so far form a valid CSV.
    """
    import sys
    import time

    from tqdm import tqdm

    boom = study.boom
    if poses.ndim != 2 or poses.shape[1] != len(boom.joint_names):
        raise BoomkitError(f"poses must be (n, {len(boom.joint_names)}), got {poses.shape}")
    skipped = 0
    if not allow_outside_limits:
        inside = within_limits(boom, poses)
        skipped = int((~inside).sum())
        poses = poses[inside]
    total = poses.shape[0] * len(study.loads)
    header = io.StringIO()
    csv.writer(header, lineterminator="\n").writerow(study.header())
    # A text stream is wrapped to keep it whole-rowed; a RowWriter takes the text itself.
    whole = out if isinstance(out, RowWriter) else _WholeRows(out)
    whole.write(header.getvalue(), 0)
    started = time.perf_counter()
    written = limited = refused = inaccurate = 0
    items = list(chunks(poses, len(study.loads), chunk))
    bar = tqdm(total=total, unit="pose", disable=not progress, file=sys.stderr, smoothing=0.1)

    def stop(signum: int, frame: object) -> None:
        raise KeyboardInterrupt  # SIGTERM ends a study as Ctrl-C does: whole rows, workers gone

    main_thread = threading.current_thread() is threading.main_thread()
    previous_term = signal.signal(signal.SIGTERM, stop) if main_thread else None
    pool = None
    interrupted = failed = False
    cluster: Generator[Chunk, None, None] | None = None
    results: Iterator[Chunk]
    try:
        if scheduler is not None:
            results = cluster = on_cluster(study, items, scheduler)
        elif jobs > 1:
            import multiprocessing

            pool = multiprocessing.get_context("spawn").Pool(
                jobs, initializer=_init_worker, initargs=(study,)
            )
            results = pool.imap(_work, items)
        else:
            results = (study.chunk(*item) for item in items)
        for piece in results:
            if piece.lines:
                whole.write("\n".join(piece.lines) + "\n", written)
            written += len(piece.lines)
            limited += piece.clamped
            refused += piece.refused
            inaccurate += piece.inaccurate
            bar.update(len(piece.lines) + piece.refused)
    except KeyboardInterrupt:
        interrupted = True
    except BaseException:
        # A closed pipe (`| head -1`), a full disk: stop the workers now, not after
        # they have computed the whole study.
        failed = True
        raise
    finally:
        if main_thread:
            signal.signal(signal.SIGTERM, previous_term)
        bar.close()
        if cluster is not None:
            cluster.close()  # cancels what is outstanding
        if pool is not None:
            if interrupted or failed:
                pool.terminate()
            else:
                pool.close()
            pool.join()
    return Summary(
        rows=written,
        total=total,
        skipped=skipped,
        limited=limited,
        interrupted=interrupted,
        seconds=time.perf_counter() - started,
        refused=refused,
        inaccurate=inaccurate,
        cut=whole.cut,
    )


def load_cases(
    densities: Sequence[float] | None,
    payloads: Sequence[float] | None,
    line_mass: float = 0.0,
    **external: Any,
) -> tuple[Load, ...]:
    """Every density × payload combination (URDF masses when no density is given).

    ``external`` (wind_pressure, wind_direction, tip_force) applies to every case.
    """
    dens: list[float | None] = list(densities) if densities else [None]
    pays = list(payloads) if payloads else [0.0]
    return tuple(
        Load(density=d, payload=p, line_mass=line_mass, **external)
        for d, p in itertools.product(dens, pays)
    )


def read_csv(path: str | Path) -> tuple[list[str], np.ndarray]:
    """A study's header and numeric cells (non-numeric cells as NaN), CSV or Parquet."""
    if Path(path).suffix.lower() == ".parquet":
        parquet = need("pyarrow.parquet")
        table = parquet.read_table(str(path))
        columns = []
        for name in table.column_names:
            column = table[name]
            if column.type == "string":
                columns.append(np.full(table.num_rows, math.nan))
            else:
                columns.append(column.to_numpy(zero_copy_only=False).astype(float))
        return list(table.column_names), np.column_stack(columns).reshape(-1, len(columns))
    with Path(path).open(newline="") as handle:
        reader = csv.reader(handle)
        header = next(reader)
        data = []
        for row in reader:
            values = []
            for cell in row:
                try:
                    values.append(float(cell))
                except ValueError:
                    values.append(math.nan)
            data.append(values)
    return header, np.array(data, dtype=float).reshape(-1, len(header))
