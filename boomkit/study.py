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
import itertools
import math
import re
import signal
import sys
import tempfile
import threading
import time
from collections.abc import Sequence
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import IO, Any

import numpy as np

from boomkit.boom import Boom, load
from boomkit.errors import BoomkitError
from boomkit.extras import need
from boomkit.files import read_text, refuse_overwriting_input
from boomkit.loads import Load, study_columns
from boomkit.numbers import decimal
from boomkit.parquet import ParquetRows
from boomkit.pipeline import ChunkArrays, Plan, chunk_results, chunks, compute_chunk, data_columns
from boomkit.rows import ZERO, CsvRows, Layout, RowWriter, StudyWriteError
from boomkit.sensors import Inclinometers
from boomkit.states import DEFAULT_THEORY

__all__ = [
    "PAPER_DENSITIES",
    "PAPER_GRID",
    "PAPER_ORIENTATIONS",
    "ZERO",
    "GridError",
    "ResidualMax",
    "RowWriter",
    "Study",
    "StudyWriteError",
    "Summary",
    "load_columns",
    "parse_grid",
    "random_poses",
    "run_study",
    "write_study",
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


def _too_many(count: float, limit: int, what: str, per: tuple[int, str] = (1, "")) -> None:
    """Refuse ``count`` poses evaluated ``per[0]`` times each beyond ``limit`` evaluations.

    ``per[1]`` says why so many times (load cases, designs); ``limit`` is ``--max-poses``.
    """
    times, why = per
    total = count * max(times, 1)
    if total > limit:
        made = f"{count:.4g} poses" + (f" × {why} = {total:.4g} evaluations" if why else "")
        raise BoomkitError(
            f"{what} makes {made}, more than the {limit:,} taken at once; coarsen it, or "
            "raise --max-poses"
        )


def parse_grid(
    spec: str, boom: Boom, max_poses: int = MAX_POSES, per: tuple[int, str] = (1, "")
) -> np.ndarray:
    """Poses of a grid specification, in [rad], (n, nv); joints not named stay at 0.

    ``paper`` is the paper's grid. Otherwise ``JOINT=START:STOP:STEP`` (inclusive) or
    ``JOINT=A|B|C`` parts, comma-separated, in degrees; a joint is named by its name or
    its index in q (``q1``).

    Raises:
        GridError: a malformed part.
        BoomkitError: more than ``max_poses`` poses, each counted ``per[0]`` times (the
            load cases, the designs, which ``per[1]`` names), before any is made.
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
                _too_many(steps, max_poses, f"--grid part '{part}'", per)
                grid = start + step * np.arange(int(steps))
            else:
                grid = np.array([_number(part, v) for v in values.split("|")])
            axes[index] = np.radians(grid)
        if not axes:
            raise GridError(spec, "no joint given")
    columns = [axes.get(k, np.zeros(1)) for k in range(len(names))]
    _too_many(math.prod(c.size for c in columns), max_poses, f"--grid '{spec}'", per)
    mesh = np.meshgrid(*columns, indexing="ij")
    return np.stack([m.reshape(-1) for m in mesh], axis=1)


def random_poses(
    boom: Boom, count: int, seed: int, max_poses: int = MAX_POSES, per: tuple[int, str] = (1, "")
) -> np.ndarray:
    """``count`` poses drawn uniformly within the joint ranges ([−π, π] where unbounded).

    Raises:
        BoomkitError: a count < 1, or beyond ``max_poses`` (see :func:`parse_grid`).
    """
    if count < 1:
        raise BoomkitError(f"--random needs a count ≥ 1, got {count}")
    _too_many(count, max_poses, f"--random {count}", per)
    rng = np.random.default_rng(seed)
    low = np.where(np.isfinite(boom.lower), boom.lower, -np.pi)
    high = np.where(np.isfinite(boom.upper), boom.upper, np.pi)
    return rng.uniform(low, high, size=(count, low.size))


def load_columns(loads: Sequence[Load]) -> tuple[list[str], list[list[float | None]]]:
    """The load columns of a study's rows, and their values for each load case.

    The one place that knows which load columns lead a study's rows (after ``pose``):
    the header, the CSV writer, the Parquet schema and the description all ask here.

    Args:
        loads: the study's load cases.

    Returns:
        The columns' names (units in them), and per load case their values in SI units
        (``None``: no value, an empty CSV cell or a Parquet null — the density of a case
        on the URDF masses).
    """
    # The load kinds declare their columns (boomkit.loads): density, payload and line
    # mass lead every study; other kinds' columns come when a load case uses them.
    return study_columns(loads)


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
        allow_large_deflection: keep poses that deflect beyond a quarter of the boom's
            length; otherwise they are left out of the rows and counted
            (:attr:`Summary.refused`), as likely unit slips.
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
        self.plan  # noqa: B018 -- checks the methods and the theory

    def __getstate__(self) -> dict:
        # Worker processes load the boom themselves: Pinocchio models do not pickle.
        state = dict(self.__dict__)
        state["_boom"] = []
        return state

    def __setstate__(self, state: dict) -> None:
        self.__dict__.update(state)

    @property
    def plan(self) -> Plan:
        """What every chunk computes."""
        return Plan(
            loads=self.loads,
            methods=self.methods,
            frame=self.frame,
            sensors=self.sensors,
            seed=self.seed,
            theory=self.theory,
            allow_large_deflection=self.allow_large_deflection,
        )

    @property
    def boom(self) -> Boom:
        """The boom, loaded once per process (from the text it carries, if it does)."""
        if not self._boom:
            if self.urdf_text is None:
                self._boom.append(load(self.urdf, self.beams))
            else:
                # On another machine the files are not there: the study brought them,
                # into a scratch folder gone once they are read (none left on a worker).
                with tempfile.TemporaryDirectory(prefix="boomkit-worker-") as scratch:
                    urdf = Path(scratch) / Path(self.urdf).name
                    urdf.write_text(self.urdf_text, encoding="utf-8")
                    beams = None
                    if self.beams_text is not None:
                        beams = Path(scratch) / Path(self.beams or "beams.toml").name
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
        names, values = load_columns(self.loads)
        cases = []
        for ld, row in zip(self.loads, values, strict=True):
            case: dict[str, Any] = dict(zip(names, row, strict=True))
            # The rest of the load case, where no column holds it.
            case.setdefault("wind_pressure_Pa", ld.wind_pressure)
            case.setdefault("wind_direction", list(ld.wind_direction))
            case.setdefault("tip_force_N", list(ld.tip_force))
            case["description"] = ld.describe()
            case["terms"] = [t.to_dict() for t in ld.terms]
            cases.append(case)
        return {
            "boomkit": version,
            "urdf": str(self.urdf),
            "beams": self.beams,
            "frame": self.frame or self.boom.default_frame,
            "joints": list(self.boom.joint_names),
            "theory": self.theory,
            "methods": list(self.methods),
            "load_cases": cases,
            "sensors": None
            if self.sensors is None
            else {"fractions": list(self.sensors.fractions), "noise_deg": self.sensors.noise_deg},
            "seed": self.seed,
        }

    def layout(self) -> Layout:
        """The columns of the rows, and the load columns' values of each load case."""
        names, values = load_columns(self.loads)
        header = ("pose", *names, *data_columns(self.boom, self.plan))
        return Layout(header, tuple(tuple(row) for row in values))

    def header(self) -> list[str]:
        """CSV column names, units in the names."""
        return list(self.layout().header)

    def chunk(self, case: int, start: int, q: np.ndarray) -> ChunkArrays:
        """The rows of poses ``q`` (indices from ``start``) under load case ``case``.

        Implausible poses are left out and named in the result, unless
        :attr:`allow_large_deflection` (see :mod:`boomkit.pipeline`).
        """
        return compute_chunk(self.boom, self.plan, case, start, q)


#: Refused (pose, load case) pairs a summary names (it counts them all).
REFUSED_NAMED = 10


@dataclass(frozen=True)
class ResidualMax:
    """A compensation method's largest residual over a study, and whether a joint was clamped.

    Where a compensation would take a joint beyond its range it is clamped at the
    limit, and the residual there says where the boom cannot go, not how well the
    method works: the largest residual of a random study is often such a pose. So the
    largest among the poses the method clamped nothing at is given too.

    Attributes:
        method: the compensation method.
        value: the largest residual [m].
        pose: the pose index of that row.
        case: the load case index of that row.
        clamped: the method clamped a joint at a limit there.
        unclamped: the largest residual among the rows it clamped no joint at [m] (NaN
            when it clamped one at every row).
    """

    method: str
    value: float
    pose: int
    case: int
    clamped: bool
    unclamped: float = math.nan

    def merged(self, other: ResidualMax) -> ResidualMax:
        """The larger of two (of the same method), with the larger unclamped maximum."""
        top = other if other.value > self.value else self
        return replace(top, unclamped=float(np.fmax(self.unclamped, other.unclamped)))

    def describe(self) -> str:
        """``paper 162 mm at a pose clamped at a joint limit (pose 12; 114 mm unclamped)``."""
        text = f"{self.method} {_mm(self.value)}"
        if not self.clamped:
            return text
        rest = "every pose clamped" if math.isnan(self.unclamped) else _mm(self.unclamped)
        return (
            f"{text} at a pose clamped at a joint limit (pose {self.pose}; "
            f"{rest} where nothing was clamped)"
        )

    def to_dict(self) -> dict[str, object]:
        """The JSON summary's entry (SI units; ``unclamped_m`` null when every row was)."""
        return {
            "m": self.value,
            "pose": self.pose,
            "load_case": self.case,
            "clamped_at_limit": self.clamped,
            "unclamped_m": None if math.isnan(self.unclamped) else self.unclamped,
        }


def _mm(value: float) -> str:
    """A length [m] in millimetres to three figures: ``162 mm``, ``9.06e-05 mm``."""
    return f"{value * 1000:.3g} mm"


def residual_maxima(piece: ChunkArrays, methods: Sequence[str]) -> list[ResidualMax]:
    """Each compensating method's largest residual in one chunk (``none`` has none)."""
    out: list[ResidualMax] = []
    if not piece.rows:
        return out
    for m in methods:
        if m == "none":  # its "residual" is the deviation: nothing was compensated
            continue
        clamped: np.ndarray
        if piece.compensations is not None:
            residual = piece.compensations[m].residual
            clamped = np.asarray(piece.compensations[m].limited.any(axis=1), dtype=bool)
        else:
            residual = piece.columns[f"{m}_residual_m"]
            clamped = np.asarray(piece.columns[f"{m}_limited"] != "", dtype=bool)
        finite = np.where(np.isfinite(residual), residual, -np.inf)
        i = int(finite.argmax())
        free = np.where(clamped, -np.inf, finite)
        top = float(free.max())
        out.append(
            ResidualMax(
                m,
                float(residual[i]),
                int(piece.pose[i]),
                piece.case,
                bool(clamped[i]),
                top if np.isfinite(top) else math.nan,
            )
        )
    return out


@dataclass(frozen=True)
class Summary:
    """How a study went.

    Attributes:
        rows: rows written.
        total: rows planned.
        skipped: poses skipped for being outside the joint limits (per load case).
        limited: rows where some method clamped a joint.
        interrupted: the study was stopped by Ctrl-C.
        seconds: wall time [s].
        refused: rows left out as implausible deflections (poses × load cases).
        inaccurate: rows outside the accuracy of the study's theory.
        cut: Ctrl-C came while a chunk was going down a pipe: part of it was written
            beyond ``rows``, and the last line may be cut.
        first_refused: the first refused rows as (pose, load case) indices, at most
            :data:`REFUSED_NAMED` of them.
        dead_centre: rows left out because a cylinder cannot hold the pose (at dead
            centre, or out of its reach) (poses × load cases).
        output: where the rows went: a path, or ``stdout``.
        kind: ``CSV`` or ``Parquet file``.
        residuals: each compensating method's largest residual (:class:`ResidualMax`).
        largest_deviation: the largest deviation of the rows written [m] (NaN when
            none was).
        largest_pose: its row's pose index (−1 when none was).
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
    first_refused: tuple[tuple[int, int], ...] = ()
    output: str = ""
    kind: str = "CSV"
    residuals: tuple[ResidualMax, ...] = ()
    largest_deviation: float = math.nan
    dead_centre: int = 0
    largest_pose: int = -1

    @property
    def maximum_note(self) -> str:
        """Where the largest deviation lies: at a sample, not a searched maximum (one line)."""
        if self.largest_pose < 0:
            return ""
        return (
            f"the largest deviation, {self.largest_deviation * 1000:.1f} mm at pose "
            f"{self.largest_pose}, is the best of the sample; `boomkit worst` searches for the "
            "maximum"
        )


def within_limits(boom: Boom, poses: np.ndarray) -> np.ndarray:
    """Which poses lie within the joint ranges (with the usual slack), (n,) bool."""
    slack = 1e-9
    return np.all((poses >= boom.lower - slack) & (poses <= boom.upper + slack), axis=1)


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
    """Run a study and write its rows to ``out`` as they are computed.

    Poses outside the joint ranges are skipped and counted (unless
    ``allow_outside_limits``); so are implausible poses — a deflection beyond a quarter
    of the boom's length, a likely unit slip — unless ``study.allow_large_deflection``.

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
        The summary; on Ctrl-C (or SIGTERM) the rows written so far are whole.
    """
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
    # A text stream gets the CSV writer; a RowWriter takes the arrays itself.
    writer = out if isinstance(out, RowWriter) else CsvRows(out, study.layout())
    writer.write_header()
    started = time.perf_counter()
    written = limited = refused = inaccurate = dead = 0
    largest, largest_pose = math.nan, -1
    first_refused: list[tuple[int, int]] = []
    residuals: dict[str, ResidualMax] = {}
    bar = tqdm(
        total=total, desc="study", unit="pose", disable=not progress, file=sys.stderr, smoothing=0.1
    )

    def stop(signum: int, frame: object) -> None:
        raise KeyboardInterrupt  # SIGTERM ends a study as Ctrl-C does: whole rows, workers gone

    main_thread = threading.current_thread() is threading.main_thread()
    previous_term = signal.signal(signal.SIGTERM, stop) if main_thread else None
    interrupted = False
    results = chunk_results(study, chunks(poses, len(study.loads), chunk), jobs, scheduler)
    try:
        for piece in results:
            writer.write(piece, written)
            written += piece.rows
            deviation = piece.columns.get("deviation_m")
            if deviation is not None and deviation.size:
                i = int(deviation.argmax())
                if not deviation[i] <= largest:  # the first row, or a larger one
                    largest, largest_pose = float(deviation[i]), int(piece.pose[i])
            limited += piece.clamped
            refused += piece.refused.size
            inaccurate += piece.inaccurate
            dead += piece.dead_centre
            if len(first_refused) < REFUSED_NAMED and piece.refused.size:
                named = piece.refused[: REFUSED_NAMED - len(first_refused)].tolist()
                first_refused += [(p, piece.case) for p in named]
            for top in residual_maxima(piece, study.methods):
                known = residuals.get(top.method)
                residuals[top.method] = top if known is None else known.merged(top)
            bar.update(piece.rows + piece.refused.size + piece.dead_centre)
    except KeyboardInterrupt:
        interrupted = True
    finally:
        if main_thread:
            signal.signal(signal.SIGTERM, previous_term)
        bar.close()
        # A closed pipe (`| head -1`), a full disk, Ctrl-C: the workers stop now, not
        # after they have computed the whole study; the cluster's work is cancelled.
        results.close()
    return Summary(
        rows=written,
        total=total,
        skipped=skipped,
        limited=limited,
        interrupted=interrupted,
        seconds=time.perf_counter() - started,
        refused=refused,
        inaccurate=inaccurate,
        cut=writer.cut,
        first_refused=tuple(first_refused),
        residuals=tuple(residuals.values()),
        largest_deviation=largest,
        largest_pose=largest_pose,
        dead_centre=dead,
    )


def write_study(
    study: Study,
    poses: np.ndarray,
    output: Path | None,
    jobs: int = 1,
    scheduler: Any = None,
    progress: bool = False,
    allow_outside_limits: bool = False,
    chunk: int = CHUNK,
) -> Summary:
    """Run a study into a file — CSV, or Parquet by the ``.parquet`` suffix — or stdout.

    The whole lifecycle of the output: an output that is one of the study's inputs is
    refused; a Dask scheduler given by its address is reached before any output is
    opened (and left after the study); a Parquet file is closed whole on success and on
    Ctrl-C (the rows done read back) and dropped when the study fails (an older file
    stays as it was); a CSV holds whole rows whatever happens (:class:`CsvRows`).

    Args:
        study: what to compute.
        poses: joint values [rad], (n, nv).
        output: the file, or ``None`` for a CSV on stdout.
        jobs: worker processes (1: this process).
        scheduler: a Dask scheduler's address (``tcp://HOST:PORT``) or
            ``distributed.Client``, or ``None``.
        progress: show a progress bar on stderr.
        allow_outside_limits: keep poses outside the joint ranges instead of skipping them.
        chunk: poses per work item.

    Returns:
        The summary (see :func:`run_study`), with where the rows went.

    Raises:
        BoomkitError: the output cannot be written, or is an input; the scheduler
            cannot be reached.
    """
    parquet = output is not None and output.suffix.lower() == ".parquet"
    if output is not None:
        _check_output(study, output, parquet)
    client = None
    if isinstance(scheduler, str):
        from boomkit.cluster import connect

        client = scheduler = connect(scheduler)  # before any output is opened
    stream: IO[str] | ParquetRows | None = None
    finished = False
    try:
        stream = _open_output(study, output, parquet)
        summary = run_study(
            study,
            poses,
            sys.stdout if stream is None else stream,
            jobs=jobs,
            progress=progress,
            allow_outside_limits=allow_outside_limits,
            chunk=chunk,
            scheduler=scheduler,
        )
        finished = True
    finally:
        if client is not None:
            client.close()
        _close_output(stream, finished)
    if isinstance(stream, ParquetRows):
        # What the file holds (a chunk taken as Ctrl-C came is in it too).
        summary = replace(summary, rows=stream.rows)
    return replace(
        summary,
        output="stdout" if output is None else str(output),
        kind="Parquet file" if parquet else "CSV",
    )


def _check_output(study: Study, output: Path, parquet: bool) -> None:
    """Refuse, before any work, an output that is an input or cannot be a Parquet file."""
    if parquet:
        need("pyarrow")
    refuse_overwriting_input(output, study.urdf, study.beams)
    if parquet and output.exists() and not output.is_file():
        raise BoomkitError(f"-o {output}: a Parquet file must be a regular file")


def _open_output(study: Study, output: Path | None, parquet: bool) -> Any:
    """The writer of ``output``: a ParquetRows, a CSV file, or ``None`` for stdout."""
    if output is None:
        return None
    if parquet:
        return ParquetRows(output, study.description(), study.layout())
    try:
        return output.open("w", newline="")
    except OSError as exc:
        raise BoomkitError(f"{output}: cannot write the CSV ({exc.strerror})") from None


def _close_output(stream: Any, finished: bool) -> None:
    """Close an output; a Parquet file whole when the study finished or was interrupted.

    The rows done of an interrupted study read back; a failed study's file is dropped.
    """
    if isinstance(stream, ParquetRows):
        if finished:
            stream.close()
        else:
            stream.abort()
    elif stream is not None:
        with contextlib.suppress(OSError):  # a write error is already being reported
            stream.close()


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
    """A study's header and numeric cells, CSV or Parquet.

    A ``METHOD_limited`` column (the joints a method clamped, ``|``-separated) reads as
    1.0 where some joint was clamped and 0.0 where none was; any other cell that is no
    number reads as NaN.
    """
    if Path(path).suffix.lower() == ".parquet":
        parquet = need("pyarrow.parquet")
        table = parquet.read_table(str(path))
        columns = []
        for name in table.column_names:
            column = table[name]
            if name.endswith("_limited"):
                columns.append(np.array([bool(v) for v in column.to_pylist()], dtype=float))
            elif column.type == "string":
                columns.append(np.full(table.num_rows, math.nan))
            else:
                columns.append(column.to_numpy(zero_copy_only=False).astype(float))
        return list(table.column_names), np.column_stack(columns).reshape(-1, len(columns))
    with Path(path).open(newline="") as handle:
        reader = csv.reader(handle)
        header = next(reader)
        flags = {k for k, name in enumerate(header) if name.endswith("_limited")}
        data = []
        for row in reader:
            values = []
            for k, cell in enumerate(row):
                if k in flags:
                    values.append(1.0 if cell else 0.0)
                    continue
                try:
                    values.append(float(cell))
                except ValueError:
                    values.append(math.nan)
            data.append(values)
    return header, np.array(data, dtype=float).reshape(-1, len(header))
