"""Stiffness calibration: the luffing EI of every flexible link from measurements.

Two kinds of measurement, alone or together:

* endpoint deviations (a total station or laser tracker), deflected − rigid [m];
* inclinometer readings on the links, each relative to its link's reference sensor at
  the joint (the layout of :mod:`boomkit.sensors`) [rad].

Both are linear in the links' luffing compliances cᵢ = 1/EIᵢ to first order:
y(q) = y₀(q) + Σᵢ cᵢ Bᵢ(q), where y₀ is the observation with every link rigid in
luffing (lateral bending and axial stretch kept as the starting model has them) and Bᵢ
the observation per unit compliance of link i alone. A reading on link i depends on cᵢ
alone (its own bending), so inclinometers separate the links that endpoint deviations,
which add every link's bending up, can confuse. Each observation is divided by its
standard deviation (``position_sigma``, ``angle_sigma``), so that metres and radians
weigh by how well they are known, and a link's readings are decorrelated (they share the
reference sensor's error); the stacked system is overdetermined and
non-negative least squares solves it (a link whose best compliance is zero is rigid).
The small geometric non-linearity of the deflected chain (second order in the
rotations) is then removed by a few fixed-point passes that re-evaluate the full model
at the fitted stiffnesses. The uncertainties come from the residual scatter.
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any
from xml.parsers import expat

import numpy as np

from boomkit import arguments
from boomkit.boom import Boom, load
from boomkit.errors import (
    ArgumentError,
    BoomkitError,
    JointLimitError,
    MeasurementError,
    ReadingUnitError,
)
from boomkit.files import read_table, read_text, table_numbers, write_checked
from boomkit.loads import Load, file_load_columns
from boomkit.sensors import inclinations
from boomkit.states import DEFAULT_THEORY, IMPLAUSIBLE_FRACTION, IMPLAUSIBLE_ROTATION

__all__ = [
    "Calibration",
    "MeasurementError",
    "Measurements",
    "Readings",
    "calibrate",
    "read_measurements",
    "read_readings",
]

#: Above this condition number of the (column-scaled) system, a warning is given.
MAX_CONDITION = 1e4
#: Scale of the compliance probe used to build the linear basis (stays in the linear regime).
PROBE = 1e-3
#: Default standard deviations of the two kinds of measurement: 1 mm for an endpoint
#: coordinate, 0.01° for one inclinometer's reading (its reference's too). Only their
#: ratio matters, and only in a combined fit.
POSITION_SIGMA = 1e-3
ANGLE_SIGMA = math.radians(0.01)
#: A sensor column whose readings are outside this ratio to the starting model's (both
#: ways) is refused: no boom is ten times softer or stiffer than its model, while a unit
#: slip is 57 (radians) or 1000 (millidegrees) times off.
MAX_MODEL_RATIO = 10.0
#: A column is judged against the model only if the model's readings there add up to
#: this many reading σ (so that noise cannot make the ratio).
MIN_SIGNAL = 10.0
#: A fit whose residuals are this many times what the stated σ explains is warned about
#: (χ²/dof 4; never less than the 99.9th percentile of χ² for the degrees of freedom).
MAX_MISFIT = 2.0
#: Units an angle column may have been written in instead of degrees: readings that
#: many times a degree's.
ANGLE_UNITS = {
    "radians": math.pi / 180,
    "milliradians": 1000 * math.pi / 180,
    "arcminutes": 60.0,
    "arcseconds": 3600.0,
    "millidegrees": 1000.0,
    "microradians": 1e6 * math.pi / 180,
}


@dataclass(frozen=True)
class Measurements:
    """Measured endpoint deviations.

    Attributes:
        q: joint values of each measured pose [rad], (m, nv).
        deviation: measured endpoint deviation, deflected − rigid, base frame [m], (m, 3).
    """

    q: np.ndarray
    deviation: np.ndarray

    def __post_init__(self) -> None:
        q = arguments.array(self.q, "q", "Measurements", (None, None), "rad")
        m = q.shape[0]
        deviation = arguments.array(
            self.deviation, "deviation", f"Measurements of {m} poses", (m, 3), "m"
        )
        object.__setattr__(self, "q", q)
        object.__setattr__(self, "deviation", deviation)


@dataclass(frozen=True)
class Readings:
    """Inclinometer readings, each relative to its link's reference sensor at the joint.

    Attributes:
        q: joint values of each pose [rad], (m, nv).
        fractions: where the sensors sit on every flexible link, fractions of its span, (k,).
        gamma: reading − reference of sensor j on link i at each pose [rad], (m, nlinks, k).
        source: where they were read from (named in errors; empty when made in Python).
    """

    q: np.ndarray
    fractions: tuple[float, ...]
    gamma: np.ndarray
    source: str = ""

    def __post_init__(self) -> None:
        fractions = _check_fractions(self.fractions)
        q = arguments.array(self.q, "q", "Readings", (None, None), "rad")
        m, k = q.shape[0], len(fractions)
        where = f"Readings of {m} poses, {k} sensors a link"
        gamma = arguments.array(self.gamma, "gamma", where, (m, None, k), "rad")
        object.__setattr__(self, "fractions", fractions)
        object.__setattr__(self, "q", q)
        object.__setattr__(self, "gamma", gamma)


def _check_fractions(fractions: object) -> tuple[float, ...]:
    """Sensor positions for calibration: one or more distinct fractions in (0, 1].

    (Method ③ of :mod:`boomkit.sensors` needs three; a fit of EI needs only one.)
    """
    try:
        if isinstance(fractions, str | bytes):
            raise TypeError
        values = tuple(float(f) for f in fractions)  # type: ignore[attr-defined]
    except (TypeError, ValueError, OverflowError):
        raise ArgumentError(
            "fractions", fractions, "sensor positions, fractions of the span in (0, 1]"
        ) from None
    if not values or any(not (0.0 < f <= 1.0) for f in values) or len(set(values)) < len(values):
        raise BoomkitError(
            f"sensor positions ({', '.join(f'{f:g}' for f in values)}) must be one or more "
            "distinct fractions of the span in (0, 1], e.g. 0.33 0.67 1"
        )
    return values


def _check_boom(boom: object, where: str) -> None:
    if not isinstance(boom, Boom):
        raise ArgumentError("boom", boom, "a boomkit.Boom (boomkit.load(path) makes one)", where)


def _joint_order(header: list[str], names: list[str]) -> list[str] | None:
    """The joint columns of a header: joint names, ``q0 … qN`` or a study's ``q0_deg …``."""
    for order in (
        names,
        [f"q{k}" for k in range(len(names))],
        [f"q{k}_deg" for k in range(len(names))],
    ):
        if all(c in header for c in order):
            return order
    return None


def read_readings(
    path: str | Path,
    boom: Boom,
    fractions: tuple[float, ...] | list[float],
    allow_outside_limits: bool = False,
    load: Load | None = None,
) -> Readings:
    """Read an inclinometer CSV: joint columns in degrees, then ``LINK_gammaJ_deg``.

    Joint columns are named by the boom's joint names, ``q0 … qN`` or ``q0_deg …`` (a
    study's). Sensor J (1 … k, in the order of ``fractions``) on flexible link LINK
    reads ``LINK_gammaJ_deg``: its reading minus the link's reference reading, in
    degrees. Other columns (a study's) are ignored, but a ``…_gamma…_deg`` column that
    names no link or sensor is refused.

    A study's load columns (``density_kg_m3``, ``payload_kg``, ``line_mass_kg_m``), when
    there, must hold the one load case ``load`` the fit is for.

    Raises:
        MeasurementError: missing file or columns, a cell that is not a number, a pose
            outside the joint ranges, rows of another or of several load cases; with row
            and column.
    """
    path = arguments.path(path, "path", "read_readings")
    _check_boom(boom, "read_readings")
    arguments.flag(allow_outside_limits, "allow_outside_limits", "read_readings")
    arguments.load_case(load, "read_readings")
    fractions = _check_fractions(fractions)
    names = list(boom.joint_names)
    links = [f.name for f in boom.flex_links]
    k = len(fractions)
    wanted = [f"{link}_gamma{j}_deg" for link in links for j in range(1, k + 1)]
    header, rows = read_table(path, "the inclinometer CSV", MeasurementError)
    stray = [h for h in header if re.fullmatch(r".+_gamma\d+_deg", h) and h not in wanted]
    if stray:
        raise MeasurementError(
            str(path),
            f"column(s) {', '.join(stray)} name no sensor of this layout: expected "
            f"LINK_gammaJ_deg for links {', '.join(links)} and J = 1 … {k} (--at gives {k} "
            "fractions)",
        )
    order = _joint_order(header, names)
    missing = [c for c in wanted if c not in header]
    if order is None or missing:
        what = ", ".join(missing) if missing else f"the joint columns ({', '.join(names)})"
        raise MeasurementError(
            str(path),
            f"missing {what}; expected joint columns ({', '.join(names)} or q0_deg …) and "
            f"{', '.join(wanted[:3])}{' …' if len(wanted) > 3 else ''} in degrees",
        )
    _check_load_columns(path, header, rows, load or Load())
    values = table_numbers(path, header, rows, [*order, *wanted], MeasurementError)
    q = np.radians(values[:, : len(names)])
    _check_poses(path, boom, q, allow_outside_limits)
    gamma = np.radians(values[:, len(names) :]).reshape(-1, len(links), k)
    return Readings(q=q, fractions=fractions, gamma=gamma, source=str(path))


def _column(links: tuple[str, ...] | list[str], link: int, sensor: int) -> str:
    return f"{links[link]}_gamma{sensor + 1}_deg"


def _unit(factor: float) -> str:
    """What readings ``factor`` times the degrees they should be were likely written in."""
    if factor > 0:
        name, scale = min(ANGLE_UNITS.items(), key=lambda u: abs(math.log(factor / u[1])))
        if abs(math.log(factor / scale)) < math.log(2.0):
            return f"{name} where degrees are meant?"
    if factor < 0:
        return "the opposite sign (the paper's, sag positive, or a sensor mounted reversed)?"
    return "another unit, or the readings of another boom?"


def _check_reading_bound(readings: Readings, links: tuple[str, ...] | list[str]) -> None:
    """Refuse a reading no bent boom gives: a link's own bending beyond 0.3 rad.

    γ = reading − reference is 0 on a rigid link whatever its pose, and a link bends by a
    few degrees; beyond the unit-slip limit of a link's rotation (the statics refuse
    that too) the column is in another unit.

    Raises:
        ReadingUnitError: naming the column, the reading and the likely unit.
    """
    where = readings.source or "the readings"
    limit = math.degrees(IMPLAUSIBLE_ROTATION)
    with np.errstate(over="ignore"):
        gamma = np.degrees(np.abs(np.asarray(readings.gamma, dtype=float)))
    for i, j in np.ndindex(*gamma.shape[1:]):
        bad = np.flatnonzero(~np.isfinite(gamma[:, i, j]))
        if bad.size:
            raise ReadingUnitError(
                where,
                _column(links, i, j),
                math.nan,
                f"the reading of pose {bad[0] + 1} is not a finite number; give degrees",
            )
        worst = int(np.argmax(gamma[:, i, j]))
        if gamma[worst, i, j] > limit:
            value = float(np.degrees(readings.gamma[worst, i, j]))
            raise ReadingUnitError(
                where,
                _column(links, i, j),
                math.nan,
                f"a reading of {value:g}° (pose {worst + 1}) is more than any bent boom's "
                f"(γ = reading − reference is a link's own bending, at most {limit:.1f}° = "
                f"{IMPLAUSIBLE_ROTATION} rad): millidegrees or another unit where degrees "
                "are meant? give degrees",
            )


def check_readings(
    readings: Readings, links: tuple[str, ...], predicted: np.ndarray, angle_sigma: float
) -> None:
    """Refuse a sensor column no plausible boom could read (a unit slip, most likely).

    First against the starting model: a column whose readings are far from the model's
    (:func:`_check_reading_scale`, which names the likely unit); then against the bound
    that holds whatever the model (:func:`_check_reading_bound`).

    Args:
        readings: the readings.
        links: the flexible links, in the order of ``readings.gamma``.
        predicted: the starting model's readings at the same poses [rad], as ``gamma``.
        angle_sigma: standard deviation of one reading [rad].

    Raises:
        ReadingUnitError: naming the column, what is wrong and the likely unit.
    """
    _check_reading_scale(readings, links, predicted, angle_sigma)
    _check_reading_bound(readings, links)


def _check_reading_scale(
    readings: Readings, links: tuple[str, ...], predicted: np.ndarray, angle_sigma: float
) -> None:
    """Refuse a sensor column whose readings are far from the starting model's.

    A reading depends on its own link's compliance alone, so each column's least-squares
    ratio to the starting model's readings at the same poses is that link's EI_start /
    EI. No boom is :data:`MAX_MODEL_RATIO` times off its model; a column in radians is
    57 times below it. Columns where the model reads too little to judge against the
    noise (:data:`MIN_SIGNAL`) are left to the fit.

    Raises:
        ReadingUnitError: naming the column, the ratio and the likely unit.
    """
    where = readings.source or "the readings"
    noise = math.sqrt(2.0) * angle_sigma  # a relative reading is the difference of two
    for i, j in np.ndindex(*predicted.shape[1:]):
        model, read = predicted[:, i, j], readings.gamma[:, i, j]
        signal = float(np.sqrt(model @ model))
        if signal < MIN_SIGNAL * noise:
            continue
        with np.errstate(over="ignore", invalid="ignore"):
            ratio = float(model @ read) / signal**2
            size_read = math.degrees(float(np.sqrt(np.mean(read**2))))
        if not math.isfinite(ratio) or 1.0 / MAX_MODEL_RATIO <= ratio <= MAX_MODEL_RATIO:
            continue  # (readings beyond floating point are the bound's to refuse)
        size = f"{ratio:.3g}×" if abs(ratio) >= 1 or ratio <= 0 else f"1/{1 / ratio:.3g} of"
        raise ReadingUnitError(
            where,
            _column(links, i, j),
            ratio,
            f"its readings are {size} what the starting model reads at these poses (RMS "
            f"{size_read:.3g}° against "
            f"{math.degrees(signal / math.sqrt(model.size)):.3g}°; no boom is "
            f"{MAX_MODEL_RATIO:g}× softer or stiffer than its model): {_unit(ratio)} give "
            'γ = reading − reference in degrees (see the manual, "Inclinometers")',
        )


def _check_load_columns(
    path: str | Path, header: list[str], rows: list[list[str]], load: Load
) -> None:
    """Refuse a study's rows taken under a load case other than the one fitted.

    Every load column of the file (any kind's, :func:`boomkit.loads.column_kind`) and
    every column of the fitted load case must hold one value, the fitted case's.
    """
    for column in file_load_columns(str(path), header, rows, load, MeasurementError):
        option = column.kind.flag or column.kind.kind
        if len(column.found) > 1:
            raise MeasurementError(
                str(path),
                f"its rows were taken under several load cases ({column.name} "
                f"{', '.join(sorted(_shown(v) for v in column.found))}): "
                f"fit one load case at a time, giving its {option}",
            )
        if not column.agrees:
            (only,) = column.found
            raise MeasurementError(
                str(path),
                f"its rows were taken with {column.name} {_shown(only)}, but the fit is for "
                f"{_shown(column.expected)}: "
                + (f"leave out {option}" if only is None else f"give {option} {only:g}"),
            )


def _shown(value: float | None) -> str:
    return "URDF masses" if value is None else f"{value:g}"


def _check_poses(path: str | Path, boom: Boom, q: np.ndarray, allow_outside_limits: bool) -> None:
    for line, row in enumerate(q, start=2):
        try:
            boom.check_q(row, allow_outside_limits)
        except JointLimitError as exc:
            raise MeasurementError(str(path), f"row {line}: {exc}") from None


def read_measurements(
    path: str | Path, boom: Boom, allow_outside_limits: bool = False
) -> Measurements:
    """Read a measurement CSV: joint columns in degrees, then ``dx, dy, dz`` in metres.

    Joint columns are named by the boom's joint names or ``q0 … qN`` in order.

    Raises:
        MeasurementError: missing file, missing columns, non-numeric cells, wrong
            number of joints, a pose outside the joint ranges; with row and column.
    """
    path = arguments.path(path, "path", "read_measurements")
    _check_boom(boom, "read_measurements")
    arguments.flag(allow_outside_limits, "allow_outside_limits", "read_measurements")
    names = list(boom.joint_names)
    numbered = [f"q{k}" for k in range(len(names))]
    header, rows = read_table(path, "the measurement CSV", MeasurementError)
    expected = f"{', '.join(names)} (or {', '.join(numbered)}) and dx, dy, dz"
    joint_cols = [h for h in header if h not in ("dx", "dy", "dz")]
    if not (set(joint_cols) <= set(names) or set(joint_cols) <= set(numbered)):
        unknown = [h for h in joint_cols if h not in names and h not in numbered]
        raise MeasurementError(
            str(path), f"unknown column(s) {', '.join(unknown)}; expected {expected}"
        )
    order = names if set(joint_cols) <= set(names) and joint_cols else numbered
    missing = [h for h in [*order, "dx", "dy", "dz"] if h not in header]
    if missing:
        if all(m in order for m in missing) and len(joint_cols) != len(names):
            raise MeasurementError(
                str(path),
                f"{len(joint_cols)} joint column(s), but the boom has {len(names)} joints "
                f"({', '.join(names)})",
            )
        raise MeasurementError(
            str(path), f"missing column(s) {', '.join(missing)}; expected {expected}"
        )
    values = table_numbers(path, header, rows, [*order, "dx", "dy", "dz"], MeasurementError)
    q = np.radians(values[:, : len(names)])
    _check_poses(path, boom, q, allow_outside_limits)
    deviation = values[:, len(names) :]
    length = sum(f.length for f in boom.flex_links)
    for line, d in enumerate(np.linalg.norm(deviation, axis=1), start=2):
        if length and d > IMPLAUSIBLE_FRACTION * length:
            raise MeasurementError(
                str(path),
                f"row {line}: a deviation of {d:g} m is {100 * d / length:.3g} % "
                f"of the boom's {length:.4g} m: millimetres where metres are meant?",
            )
    return Measurements(q=q, deviation=deviation)


@dataclass(frozen=True)
class Calibration:
    """Result of a stiffness calibration.

    Attributes:
        links: names of the flexible links.
        ei_start: their luffing EI in the starting model [N·m²].
        ei_fit: fitted luffing EI [N·m²]; ``inf`` for a link found rigid.
        ei_relative_std: one-sigma relative uncertainty of each fitted EI from the
            residual scatter (``nan`` when undetermined).
        residuals: measured − modelled endpoint deviation at each pose [m], (m, 3)
            ((0, 3) without endpoint measurements).
        condition: condition number of the column-scaled linear system.
        warnings: what the poses leave undetermined, and links found rigid.
        undetermined: the links whose stiffness the poses do not determine.
        reading_residuals: measured − modelled inclinometer readings [rad],
            (m_r, nlinks, k) ((0, nlinks, 0) without readings).
        misfits: the warnings (also in ``warnings``) that a kind of measurement has
            residuals several times what its stated σ explains.
    """

    links: tuple[str, ...]
    ei_start: np.ndarray
    ei_fit: np.ndarray
    ei_relative_std: np.ndarray
    residuals: np.ndarray
    condition: float
    warnings: tuple[str, ...]
    undetermined: tuple[str, ...] = ()
    reading_residuals: np.ndarray = field(default_factory=lambda: np.zeros((0, 0, 0)))
    misfits: tuple[str, ...] = ()

    @property
    def rms(self) -> float:
        """RMS of the endpoint residual vectors' lengths [m] (``nan`` without any)."""
        if not self.residuals.size:
            return math.nan
        return float(np.sqrt(np.mean(np.sum(self.residuals**2, axis=1))))

    @property
    def reading_rms(self) -> float:
        """RMS of the reading residuals [rad] (``nan`` without readings)."""
        if not self.reading_residuals.size:
            return math.nan
        return float(np.sqrt(np.mean(self.reading_residuals**2)))

    def to_dict(self) -> dict[str, Any]:
        """The JSON form: every link's fitted EI and its uncertainty, and the residuals.

        A link found rigid has ``EI`` ``None`` (and ``rigid`` true); what is undefined
        (an uncertainty the poses leave open, the RMS of no residuals) is ``None``.
        """
        return {
            "links": [
                {
                    "name": name,
                    "EI_start": float(e0),
                    "EI": None if math.isinf(e) else float(e),
                    "rigid": bool(math.isinf(e)),
                    "EI_relative_std": None if math.isnan(s) else float(s),
                }
                for name, e0, e, s in zip(
                    self.links, self.ei_start, self.ei_fit, self.ei_relative_std, strict=True
                )
            ],
            "residuals": self.residuals.tolist(),
            "rms": None if math.isnan(self.rms) else self.rms,
            "reading_residuals": self.reading_residuals.tolist(),
            "reading_rms": None if math.isnan(self.reading_rms) else self.reading_rms,
            "condition": self.condition,
            "warnings": list(self.warnings),
        }


def with_luffing_stiffness(boom: Boom, ei: np.ndarray) -> Boom:
    """A copy of ``boom`` whose flexible links have luffing stiffness ``ei`` [N·m²]."""
    flex = tuple(
        replace(f, spec=replace(f.spec, EI=float(e)))
        for f, e in zip(boom.flex_links, ei, strict=True)
    )
    return Boom(replace(boom.boom_model, flex_links=flex))


@dataclass(frozen=True)
class _Observations:
    """What was measured, and how to model it, as one vector in units of its σ."""

    measurements: Measurements | None
    readings: Readings | None
    load: Load | None
    theory: str
    position_sigma: float
    angle_sigma: float

    def _factor(self) -> np.ndarray:
        """L with L Lᵀ the covariance of one link's relative readings over σ², (k, k).

        The k readings of a link share its reference sensor's error: γⱼ = aⱼ − a₀ has
        covariance σ² (I + 1 1ᵀ). Whitening by L⁻¹ makes the fit the best linear one and
        its uncertainties right (plain least squares would understate them).
        """
        assert self.readings is not None
        k = len(self.readings.fractions)
        return np.linalg.cholesky(np.eye(k) + np.ones((k, k)))

    def _white(self, gamma: np.ndarray) -> np.ndarray:
        white = np.linalg.inv(self._factor()) / self.angle_sigma
        return (gamma @ white.T).reshape(-1)

    def start_readings(self, boom: Boom) -> np.ndarray:
        """The readings ``boom`` gives at the readings' poses [rad], (m_r, nlinks, k)."""
        assert self.readings is not None
        engine = boom.engine(self.load, theory=self.theory)
        state = engine.evaluate(self.readings.q, sensor_fractions=self.readings.fractions)
        engine.drive.refuse(state)  # a reading at dead centre: as its pose alone would
        reference, angles, _ = inclinations(engine, state)
        return angles - reference[..., None]

    def measured(self) -> np.ndarray:
        parts = [np.zeros(0)]
        if self.measurements is not None:
            parts.append(self.measurements.deviation.reshape(-1) / self.position_sigma)
        if self.readings is not None:
            parts.append(self._white(self.readings.gamma))
        return np.concatenate(parts)

    def model(self, boom: Boom) -> np.ndarray:
        engine = boom.engine(self.load, theory=self.theory)
        parts = [np.zeros(0)]
        if self.measurements is not None:
            measured = engine.evaluate(self.measurements.q)
            engine.drive.refuse(measured)  # no number to fit where no cylinder holds it
            deviation = measured.deviation_vector
            parts.append(deviation.reshape(-1) / self.position_sigma)
        if self.readings is not None:
            state = engine.evaluate(self.readings.q, sensor_fractions=self.readings.fractions)
            engine.drive.refuse(state)
            reference, angles, _ = inclinations(engine, state)
            parts.append(self._white(angles - reference[..., None]))
        return np.concatenate(parts)

    def split(self, vector: np.ndarray, links: int) -> tuple[np.ndarray, np.ndarray]:
        """Endpoint (m, 3) [m] and reading (m_r, nlinks, k) [rad] parts of a vector."""
        m = 0 if self.measurements is None else self.measurements.q.shape[0]
        endpoint = vector[: 3 * m].reshape(m, 3) * self.position_sigma
        if self.readings is None:
            return endpoint, np.zeros((0, links, 0))
        white = vector[3 * m :].reshape(self.readings.gamma.shape)
        return endpoint, (white @ self._factor().T) * self.angle_sigma

    @property
    def poses(self) -> int:
        return sum(x.q.shape[0] for x in (self.measurements, self.readings) if x is not None)


def calibrate(
    boom: Boom,
    measurements: Measurements | None,
    load: Load | None = None,
    passes: int = 6,
    theory: str = DEFAULT_THEORY,
    readings: Readings | None = None,
    position_sigma: float = POSITION_SIGMA,
    angle_sigma: float = ANGLE_SIGMA,
) -> Calibration:
    """Fit every flexible link's luffing EI to endpoint deviations, readings, or both.

    Args:
        boom: the starting model (its EI values set the probe scale; lateral and axial
            stiffnesses are kept).
        measurements: measured poses and endpoint deviations, or ``None``.
        load: the load case the measurements were taken under.
        passes: fixed-point passes against the full (non-linear) model.
        theory: ``linear`` or ``second-order``: the model the observations are fitted with.
        readings: inclinometer readings relative to each link's reference, or ``None``.
        position_sigma: standard deviation of an endpoint coordinate [m].
        angle_sigma: standard deviation of one inclinometer's reading [rad] (a relative
            reading, the difference of two, has √2 times it).

    Returns:
        The calibration.
    """
    from scipy.optimize import nnls  # only calibration needs SciPy: keep it off `pose`

    where = "boomkit.calibrate"
    _check_boom(boom, where)
    if measurements is not None and not isinstance(measurements, Measurements):
        raise ArgumentError("measurements", measurements, "a Measurements or None", where)
    if readings is not None and not isinstance(readings, Readings):
        raise ArgumentError("readings", readings, "a Readings or None", where)
    arguments.load_case(load, where)
    arguments.count(passes, "passes", where, minimum=0)
    arguments.theory(theory, where)
    position_sigma = arguments.positive(position_sigma, "position_sigma", where, "m")
    angle_sigma = arguments.positive(angle_sigma, "angle_sigma", where, "rad")
    nv, nl = len(boom.joint_names), len(boom.flex_links)
    for what, given in (("measurements", measurements), ("readings", readings)):
        if given is not None and given.q.shape[1] != nv:
            raise ArgumentError(
                what, given, f"of poses of {nv} joint values, its q (m, {nv})", where,
                f"<{type(given).__name__} with q of shape {given.q.shape}>",
            )  # fmt: skip
    if readings is not None and readings.gamma.shape[1] != nl:
        raise ArgumentError(
            "readings", readings, f"of the boom's {nl} flexible link(s), its gamma (m, {nl}, k)",
            where, f"<Readings with gamma of shape {readings.gamma.shape}>",
        )  # fmt: skip
    names = tuple(f.name for f in boom.flex_links)
    if not names:
        raise BoomkitError("the boom has no flexible link to calibrate; add <beam> elements")
    if measurements is None and readings is None:
        raise BoomkitError("nothing to calibrate from: give endpoint measurements or readings")
    obs = _Observations(measurements, readings, load, theory, position_sigma, angle_sigma)
    if readings is not None:
        check_readings(readings, names, obs.start_readings(boom), angle_sigma)
    ei0 = np.array([f.spec.EI for f in boom.flex_links])
    n = len(names)
    base = obs.model(with_luffing_stiffness(boom, np.full(n, math.inf)))
    basis = np.empty((base.size, n))
    for i in range(n):
        ei = np.full(n, math.inf)
        ei[i] = ei0[i] / PROBE
        probe = obs.model(with_luffing_stiffness(boom, ei))
        basis[:, i] = (probe - base) / (PROBE / ei0[i])
    scale = np.linalg.norm(basis, axis=0)
    scale[scale == 0] = 1.0
    scaled = basis / scale
    singular = np.linalg.svd(scaled, compute_uv=False)
    condition = float(singular[0] / singular[-1]) if singular[-1] > 0 else math.inf
    target = obs.measured() - base
    c, _ = nnls(basis, target)
    for _ in range(passes):
        ei_fit = np.where(c > 0, 1.0 / np.where(c > 0, c, 1.0), math.inf)
        nonlinear = obs.model(with_luffing_stiffness(boom, ei_fit)) - base - basis @ c
        c_new, _ = nnls(basis, target - nonlinear)
        done = np.allclose(c_new, c, rtol=1e-10, atol=0)
        c = c_new
        if done:
            break
    ei_fit = np.where(c > 0, 1.0 / np.where(c > 0, c, 1.0), math.inf)
    residual = obs.measured() - obs.model(with_luffing_stiffness(boom, ei_fit))
    dof = target.size - n
    warnings = []
    rel_std = np.full(n, math.nan)
    weak: list[str] = []
    if condition > MAX_CONDITION or dof <= 0:
        _, _, vt = np.linalg.svd(scaled)
        weak = sorted({names[k] for k in np.flatnonzero(np.abs(vt[-1]) > 0.3)})
        warnings.append(
            f"the {obs.poses} measured pose(s) do not determine the stiffness of "
            f"{', '.join(weak)} (condition number {condition:.3g}); measure more poses "
            "that bend the links differently (links extended, folded, at several θ1)"
        )
    if dof > 0 and math.isfinite(condition):
        sigma2 = float(residual @ residual) / dof
        cov = sigma2 * np.linalg.pinv(basis.T @ basis)
        with np.errstate(divide="ignore", invalid="ignore"):
            rel_std = np.sqrt(np.clip(np.diag(cov), 0, None)) / c
    for name, ck in zip(names, c, strict=True):
        if ck == 0:
            warnings.append(f"link '{name}' fits best as rigid in luffing (EI = inf)")
    # An undetermined stiffness has no uncertainty to give, least of all zero.
    known = np.array([name not in weak for name in names]) & (c > 0)
    endpoint, readings_left = obs.split(residual, n)
    misfits = _misfits(obs, residual, dof, endpoint, readings_left)
    warnings += misfits
    return Calibration(
        links=names,
        ei_start=ei0,
        ei_fit=ei_fit,
        ei_relative_std=np.where(known, rel_std, math.nan),
        residuals=endpoint,
        condition=condition,
        warnings=tuple(warnings),
        undetermined=tuple(weak),
        reading_residuals=readings_left,
        misfits=tuple(misfits),
    )


def _misfits(
    obs: _Observations, residual: np.ndarray, dof: int, endpoint: np.ndarray, left: np.ndarray
) -> list[str]:
    """A warning for each kind of measurement whose residuals its stated σ cannot explain.

    ``residual`` is in units of σ (whitened), so that χ² = Σ residual² has ``dof``
    degrees of freedom; each kind is judged by its share of it, against
    :data:`MAX_MISFIT` (or the 99.9th percentile of χ²/dof when the degrees of freedom
    are too few for it to mean much).
    """
    from scipy.stats import chi2

    if dof <= 0:
        return []
    out = []
    m = endpoint.shape[0]
    endpoint_rms = 1000 * float(np.sqrt(np.mean(np.sum(endpoint**2, 1)))) if m else 0.0
    reading_rms = math.degrees(float(np.sqrt(np.mean(left**2)))) if left.size else 0.0
    parts = [
        ("endpoint", residual[: 3 * m], endpoint_rms, " mm", 1000 * obs.position_sigma,
         "coordinate", "--position-sigma"),
        ("reading", residual[3 * m :], reading_rms, "°", math.degrees(obs.angle_sigma),
         "reading", "--angle-sigma"),
    ]  # fmt: skip
    for kind, white, rms, unit, sigma, per, option in parts:
        if not white.size:
            continue
        share = dof * white.size / residual.size
        ratio = math.sqrt(float(white @ white) / share)
        bound = max(MAX_MISFIT, math.sqrt(float(chi2.ppf(0.999, share)) / share))
        if ratio > bound and rms > 0:
            out.append(
                f"the {kind} residuals (RMS {rms:.3g}{unit}) are {ratio:.2g}× what the "
                f"stated σ of {sigma:.3g}{unit} per {per} explains "
                f"({rms / ratio:.3g}{unit}): the fitted EIs are suspect; check for "
                "measurements of another boom, pose or load case, or state their σ "
                f"({option})"
            )
    return out


def _format_ei(value: float) -> str:
    return "inf" if math.isinf(value) else f"{value:.6g}"


def _element_offsets(data: bytes) -> tuple[dict[str, int], dict[str, int]]:
    """Byte offsets of each real ``<link>``'s ``<beam>`` start tag and ``</link>`` end tag.

    expat reports elements only, never what a comment holds, so a commented-out copy of
    a link cannot be mistaken for the link.
    """
    parser = expat.ParserCreate()
    beams: dict[str, int] = {}
    ends: dict[str, int] = {}
    stack: list[str] = []

    def start(tag: str, attrs: dict[str, str]) -> None:
        if tag == "link":
            stack.append(attrs.get("name", ""))
        elif tag == "beam" and stack:
            beams.setdefault(stack[-1], parser.CurrentByteIndex)

    def end(tag: str) -> None:
        if tag == "link" and stack:
            ends[stack.pop()] = parser.CurrentByteIndex

    parser.StartElementHandler = start
    parser.EndElementHandler = end
    parser.Parse(data, True)
    return beams, ends


def write_calibrated_urdf(boom: Boom, result: Calibration, out: str | Path) -> Path:
    """Write a copy of the boom's URDF with only the ``<beam>`` EI values changed.

    The elements are found by parsing the XML, not by searching its text: a
    commented-out copy of a link is left alone, and every other byte of the file stays
    as it was. A link whose beam came from a side file gets a ``<beam>`` element with
    all of its properties. The file is written whole or not at all, then loaded back to
    check it.
    """
    data = read_text(boom.urdf_path, "the URDF").encode("utf-8")
    try:
        beams, ends = _element_offsets(data)
    except expat.ExpatError as exc:
        raise BoomkitError(f"{boom.urdf_path}: malformed XML ({exc})") from None
    edits: list[tuple[int, int, bytes]] = []  # (start, end, replacement), byte offsets
    for flex, ei in zip(boom.flex_links, result.ei_fit, strict=True):
        if flex.name in beams:
            begin = beams[flex.name]
            close = data.index(b">", begin) + 1
            tag = data[begin:close].decode("utf-8")
            new = re.sub(
                r"(\bEI\s*=\s*)([\"'])[^\"']*\2", rf'\g<1>"{_format_ei(ei)}"', tag, count=1
            )
            edits.append((begin, close, new.encode("utf-8")))
        elif flex.name in ends:
            spec = flex.spec
            attrs = {
                "EI": ei,
                "EI_lateral": spec.EI_lateral,
                "EA": spec.EA,
                "GJ": spec.GJ,
                "A": spec.A,
            }
            parts = [
                f'{k}="{_format_ei(v)}"'
                for k, v in attrs.items()
                if v is not None and not (k in ("EA", "GJ") and math.isinf(v))
            ]
            if spec.tip:
                parts.append(f'tip="{spec.tip}"')
            at = ends[flex.name]
            edits.append((at, at, ("  <beam " + " ".join(parts) + "/>\n  ").encode("utf-8")))
        else:
            raise BoomkitError(f'cannot find <link name="{flex.name}"> in {boom.urdf_path}')
    for begin, close, replacement in sorted(edits, reverse=True):
        data = data[:begin] + replacement + data[close:]
    out = Path(out)
    # Loaded back before it is written: a fit the loader refuses never replaces `out`.
    write_checked(out, data.decode("utf-8"), load, "the calibrated URDF")
    return out
