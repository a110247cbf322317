"""Simulated inclinometers and the paper's compensation-angle methods ①②③.

An inclinometer mounted on a link reads the absolute inclination of the bent
centreline where it sits: the angle, about the (horizontal) joint axis, from the
horizontal to the centreline's tangent, in [rad]. A reference sensor sits at the head
of every link (x = 0, at its joint); the differences γ(x) = reading(x) − reading(0)
are the link's own tangential deformation angles of the paper's section 3.3.

Signs: boomkit's beam frame has y up the luffing plane, so a sagging link has
negative deflection v and negative γ, and the compensation angle Δθ = −v(L)/L that
re-aims its chord is positive (luff up). The paper counts sag as positive; its w and
γ are boomkit's −v and −γ.

Methods, per link (L its span):

* ① endpoint deflection measured (laser): Δθ = w/L (equation (1));
* ② tip angle γ(L) measured: equation (24), Δθ = tan γ − (qL³/24 + PL²/6 + ML/2)/EI,
  with the load terms of a correct cantilever (the paper's notes) computed from the
  model — or the plain Δθ ≈ γ; the paper's own form, with the joint torque τ in place
  of the tip loads, is kept as ``eq24_paper`` for comparison;
* ③ three or more sensors: fit tan γ(x) = k₁x³ + k₂x² + k₃x (equation (25), least
  squares beyond three), integrate to w(L) = k₁L⁴/4 + k₂L³/3 + k₃L²/2, Δθ = w/L
  (equations (28)–(31) with K₃ = k₁/4, K₂ = k₂/3, K₁ = k₃/2).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from numbers import Real
from typing import TYPE_CHECKING, Any

import numpy as np

from boomkit.beam import response, root_reaction
from boomkit.compensation import BoomLike, Compensation, compensate, compensate_batch
from boomkit.defaults import DEFAULT_FRACTIONS
from boomkit.deflection import Engine, Shape
from boomkit.errors import ArgumentError, BoomkitError
from boomkit.kinematics import exp3
from boomkit.model import Load
from boomkit.states import DEFAULT_THEORY, BatchState, LinkDeflection, PoseState

if TYPE_CHECKING:
    from boomkit.boom import Boom

__all__ = [
    "DEFAULT_FRACTIONS",
    "Inclinometers",
    "LinkEstimate",
    "LinkReadings",
    "MonteCarlo",
    "SensorLayoutError",
    "SensorReport",
    "SensorSource",
    "estimate",
    "fit_coefficients",
    "fit_dtheta",
    "fit_slope",
    "inclinations",
    "monte_carlo",
    "read",
    "report",
]


#: Most Monte Carlo trials taken in one run (each is a whole sensor-fed compensation).
MAX_TRIALS = 100_000
#: Largest condition number of the scaled system (25) that a layout may have.
MAX_CONDITION = 1e6


class SensorLayoutError(BoomkitError):
    """An inclinometer layout cannot determine the slope polynomial."""

    def __init__(self, fractions: Sequence[float] | np.ndarray, reason: str) -> None:
        self.fractions = tuple(fractions)
        layout = ", ".join(f"{f:g}" for f in self.fractions)
        super().__init__(
            f"inclinometer layout at fractions ({layout}) of the span: {reason}; use three or "
            "more distinct positions away from the joint, e.g. 0.33 0.67 1.0"
        )


def _check_layout(fractions: Sequence[float] | np.ndarray) -> None:
    f = np.asarray(fractions, dtype=float)
    if f.ndim != 1 or f.size < 3:
        raise SensorLayoutError(fractions, f"method ③ needs at least 3 sensors, got {f.size}")
    if not np.all(np.isfinite(f)) or np.any(f > 1.0) or np.any(f < 0.0):
        raise SensorLayoutError(fractions, "positions must be fractions in (0, 1]")
    if np.any(f < 1e-6):
        raise SensorLayoutError(
            fractions, "a sensor at x = 0 coincides with the reference sensor and measures nothing"
        )
    if np.unique(np.round(f, 9)).size != f.size:
        raise SensorLayoutError(fractions, "two sensors share one position")
    cond = np.linalg.cond(np.column_stack([f**3, f**2, f]))
    if cond > MAX_CONDITION:
        raise SensorLayoutError(
            fractions, f"the system of equation (25) is ill-conditioned (condition {cond:.3g})"
        )


@dataclass(frozen=True)
class Inclinometers:
    """Where the sensors sit and how they err.

    Attributes:
        fractions: positions of the measuring sensors on every flexible link, as
            fractions of its span (the reference sensor at 0 is implied).
        noise_deg: standard deviation of each reading's Gaussian noise in [deg].
        bias_deg: mounting offset of every measuring sensor relative to its link's
            reference sensor in [deg].
    """

    fractions: tuple[float, ...] = DEFAULT_FRACTIONS
    noise_deg: float = 0.0
    bias_deg: float = 0.0

    def __post_init__(self) -> None:
        try:
            if isinstance(self.fractions, str | bytes):
                raise TypeError
            fractions = tuple(float(f) for f in self.fractions)
        except (TypeError, ValueError, OverflowError):
            raise ArgumentError(
                "fractions", self.fractions, "fractions of the span, e.g. (1/3, 2/3, 1)",
                "Inclinometers",
            ) from None  # fmt: skip
        object.__setattr__(self, "fractions", fractions)
        _check_layout(self.fractions)
        # A noise is a standard deviation (≥ 0); a mounting bias is an offset, either way.
        for name in ("noise_deg", "bias_deg"):
            value = getattr(self, name)
            if not isinstance(value, Real) or isinstance(value, bool):
                raise ArgumentError(name, value, "a number [deg]", "Inclinometers")
        if not (math.isfinite(self.noise_deg) and self.noise_deg >= 0):
            raise BoomkitError(
                f"noise_deg must be a standard deviation ≥ 0 in degrees, got {self.noise_deg!r}"
            )
        if not math.isfinite(self.bias_deg):
            raise BoomkitError(
                f"bias_deg must be a finite offset in degrees (either sign), got {self.bias_deg!r}"
            )

    def draw(
        self, rng: np.random.Generator | None, n_links: int, trials: int | None = None
    ) -> np.ndarray:
        """Reading errors [rad] of one measurement: (n_links, reference + sensors + tip).

        With ``trials``, that many measurements at once, (trials, n_links, k + 2), the
        same draws as ``trials`` calls one after the other.
        """
        shape: tuple[int, ...] = (n_links, len(self.fractions) + 2)
        if trials is not None:
            shape = (trials, *shape)
        noise = np.zeros(shape)
        if self.noise_deg > 0:
            if rng is None:
                raise BoomkitError("noisy inclinometers need a random generator (give a seed)")
            noise = rng.normal(0.0, math.radians(self.noise_deg), size=shape)
        noise[..., 1:] += math.radians(self.bias_deg)
        return noise


@dataclass(frozen=True)
class LinkReadings:
    """Inclinometer readings on one link.

    Attributes:
        link: link name.
        length: span L in [m].
        positions: measuring sensors' positions from the joint in [m], (k,).
        reference: absolute inclination at the head (x = 0) in [rad].
        angles: absolute inclinations at ``positions`` in [rad], (k,).
        tip_angle: absolute inclination at x = L (the tip sensor of method ②) in [rad].
    """

    link: str
    length: float
    positions: np.ndarray
    reference: float
    angles: np.ndarray
    tip_angle: float

    @property
    def gamma(self) -> np.ndarray:
        """Tangential deformation angles γ at ``positions`` in [rad], (k,)."""
        return self.angles - self.reference

    @property
    def gamma_tip(self) -> float:
        """Tangential deformation angle at the tip in [rad]."""
        return self.tip_angle - self.reference

    def to_dict(self) -> dict[str, Any]:
        """The JSON form: positions [m] and absolute inclinations [rad]."""
        return {
            "positions": self.positions.tolist(),
            "reference": self.reference,
            "angles": self.angles.tolist(),
            "tip_angle": self.tip_angle,
        }


def inclinations(
    engine: Engine, state: BatchState, errors: np.ndarray | None = None
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Simulated inclinometer readings on every flexible link at n poses.

    A sensor reads the angle, about the link's (horizontal) deflected joint axis, from
    the horizontal to the bent centreline's tangent where it sits.

    Args:
        engine: the engine that evaluated ``state``.
        state: evaluated with the layout's ``sensor_fractions``.
        errors: reading errors (…, n_links, reference + sensors + tip) [rad] from
            :meth:`Inclinometers.draw`, broadcast over the poses; none when ``None``.

    Returns:
        The reference readings at the joints (n, n_links), the sensors' (n, n_links, k)
        and the tip sensors' (n, n_links), in [rad].

    Raises:
        BoomkitError: a link's joint axis is not horizontal, so gravity defines no
            inclination about it.
    """
    gravity = engine.case.gravity
    up = -gravity / np.linalg.norm(gravity)
    n, nl, k = state.slopes.shape
    reference = np.zeros((n, nl))
    angles = np.zeros((n, nl, k))
    tip = np.zeros((n, nl))
    for index, t in enumerate(engine.tables):
        link = t.link
        rot_j = state.oMi_deflected[:, link.joint_id, :3, :3]
        axis = rot_j @ link.joint_axis
        tilt = np.abs(axis @ up)
        if np.any(tilt > 1e-6):
            worst = math.degrees(math.asin(min(1.0, float(tilt.max()))))
            raise BoomkitError(
                f"inclinometers on link '{link.name}' need a horizontal joint axis; "
                f"joint '{link.joint_name}' is {worst:.1f}° off the horizontal at this pose"
            )
        horizontal = np.cross(up, axis)
        horizontal /= np.linalg.norm(horizontal, axis=1, keepdims=True)
        # Tangents at the joint, the sensors and the tip: the span axis turned by each
        # section's own rotation, then by the joint's deflected placement.
        rotations = np.concatenate(
            [
                np.zeros((n, 1, 3)),
                state.sensor_rotation[:, index],
                state.tip_rotation_vector[:, index, None],
            ],
            axis=1,
        )
        local = exp3(rotations @ link.jRb.T) @ link.axis
        tangent = np.einsum("nij,nsj->nsi", rot_j, local)
        across = np.einsum("nsi,ni->ns", np.cross(horizontal[:, None], tangent), axis)
        read = np.arctan2(across, np.einsum("nsi,ni->ns", tangent, horizontal))
        # A link pointing along ±180° reads either side of the cut of arctan2: keep every
        # sensor within half a turn of its reference, so that reading − reference is the
        # link's own bending (a few degrees), not that minus a whole turn.
        # (Whole turns taken off, so that every other reading keeps its bits.)
        read[:, 1:] -= 2 * math.pi * np.round((read[:, 1:] - read[:, :1]) / (2 * math.pi))
        if errors is not None:
            read = read + errors[..., index, :]
        reference[:, index] = read[:, 0]
        angles[:, index] = read[:, 1:-1]
        tip[:, index] = read[:, -1]
    return reference, angles, tip


def read(
    boom: BoomLike, state: PoseState, sensors: Inclinometers, errors: np.ndarray | None = None
) -> tuple[LinkReadings, ...]:
    """Simulated readings of every flexible link's inclinometers at ``state``.

    Args:
        boom: the boom.
        state: the pose state (its deflected centrelines are what the sensors see).
        sensors: the layout.
        errors: reading errors from :meth:`Inclinometers.draw`; none when ``None``.

    Raises:
        BoomkitError: a link's joint axis is not horizontal.
    """
    engine = boom.engine(state.load, state.frame, theory=state.theory)
    batch = engine.evaluate(state.q[None], sensor_fractions=sensors.fractions)
    reference, angles, tip = inclinations(engine, batch, errors)
    fractions = np.asarray(sensors.fractions)
    return tuple(
        LinkReadings(
            link=t.link.name,
            length=float(batch.spans[0, k]),
            positions=fractions * batch.spans[0, k],
            reference=float(reference[0, k]),
            angles=angles[0, k],
            tip_angle=float(tip[0, k]),
        )
        for k, t in enumerate(engine.tables)
    )


def fit_coefficients(fractions: Sequence[float] | np.ndarray, gamma: np.ndarray) -> np.ndarray:
    """Equation (25) in span fractions: tan γ(f) = c₁f³ + c₂f² + c₃f, f = x/L.

    Solved exactly for three sensors, in the least-squares sense for more, for any
    leading shape: ``gamma`` (…, k) [rad] at ``fractions`` (k,) gives (…, 3).
    """
    _check_layout(fractions)
    f = np.asarray(fractions, dtype=float)
    return np.tan(gamma) @ np.linalg.pinv(np.column_stack([f**3, f**2, f])).T


def fit_dtheta(coefficients: np.ndarray) -> np.ndarray:
    """Method ③'s compensation angle from :func:`fit_coefficients` (…, 3) [rad].

    v(L)/L = ∫₀¹ (c₁f³ + c₂f² + c₃f) df = c₁/4 + c₂/3 + c₃/2, and Δθ = −v(L)/L.
    """
    c = coefficients
    return -(c[..., 0] / 4 + c[..., 1] / 3 + c[..., 2] / 2)


def fit_slope(positions: np.ndarray, gamma: np.ndarray, length: float) -> np.ndarray:
    """Coefficients (k₁, k₂, k₃) of tan γ(x) = k₁x³ + k₂x² + k₃x, equation (25), [1/m³ …]."""
    c = fit_coefficients(np.asarray(positions) / length, np.asarray(gamma))
    return c / np.array([length**3, length**2, length])


def slope_shape(k: np.ndarray) -> Shape:
    """The luffing-plane shapes whose slopes are tan γ(x) = k₁x³ + k₂x² + k₃x.

    ``k`` is (n, 3), one polynomial per pose; the shape takes sections (n, s).
    """

    def shape(x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        k1, k2, k3 = k[:, 0:1], k[:, 1:2], k[:, 2:3]
        v = k1 * x**4 / 4 + k2 * x**3 / 3 + k3 * x**2 / 2
        slope = k1 * x**3 + k2 * x**2 + k3 * x
        zeros = np.zeros_like(x)
        return (
            np.stack([zeros, v, zeros], axis=-1),
            np.stack([zeros, zeros, np.arctan(slope)], axis=-1),
        )

    return shape


@dataclass(frozen=True)
class LinkEstimate:
    """Compensation angle Δθ of one link by each method, in [rad] (positive luffs up).

    Attributes:
        link: link name.
        model: the model's own −v(L)/L, the "actual value" of the paper's section 4.1.2.
        laser: method ①, from the endpoint deflection (the model's, noise-free).
        eq24: method ②, equation (24) with correct cantilever load terms.
        eq24_paper: method ②, equation (24) as the paper writes it (joint torque τ).
        tip_angle: method ②, plain Δθ ≈ γ.
        fit: method ③, from the slope fit of every measuring sensor.
        coefficients: (k₁, k₂, k₃) of the fit.
    """

    link: str
    model: float
    laser: float
    eq24: float
    eq24_paper: float
    tip_angle: float
    fit: float
    coefficients: np.ndarray

    def error_rate(self, method: str) -> float:
        """(actual − calculated)/actual of ``method``, as the paper's section 4.1.2 defines it."""
        return (self.model - getattr(self, method)) / self.model if self.model else math.nan

    def to_dict(self) -> dict[str, Any]:
        """The JSON form: every method's Δθ [rad] and the fit's coefficients."""
        return {
            "name": self.link,
            "model": self.model,
            **{key: getattr(self, key) for key in ESTIMATES},
            "coefficients": self.coefficients.tolist(),
        }


#: The methods of :class:`LinkEstimate`, as its attributes are named.
ESTIMATES = ("laser", "eq24", "eq24_paper", "tip_angle", "fit")


def estimate(item: LinkDeflection, readings: LinkReadings) -> LinkEstimate:
    """Every method's compensation angle for one link from its readings and model loads."""
    L = item.length
    ei = item.stiffness.EI
    tip = response(item.stiffness, item.load, L)
    v_tip, slope_tip = tip.displacement[0, 1], tip.rotation[0, 2]
    k = fit_slope(readings.positions, readings.gamma, L)
    w_fit = k[0] * L**4 / 4 + k[1] * L**3 / 3 + k[2] * L**2 / 2
    tan_tip = math.tan(readings.gamma_tip)
    # Paper-sign quantities (sag positive): q the transverse load, τ the holding moment.
    q_sag = -(item.load.q_root[1] + item.load.q_tip[1]) / 2.0
    tau = root_reaction(item.load)[1][2]
    return LinkEstimate(
        link=item.name,
        model=-v_tip / L,
        laser=-v_tip / L,
        eq24=-(tan_tip - (slope_tip - v_tip / L)),
        eq24_paper=-tan_tip - q_sag * L**3 / (24 * ei) - tau * L / (2 * ei),
        tip_angle=-readings.gamma_tip,
        fit=-w_fit / L,
        coefficients=k,
    )


class SensorSource:
    """Deflected shapes estimated from inclinometers, for compensation (``--from-sensors``).

    At each pose it is asked for, it simulates the readings of the model's bent boom
    (with the same reading errors throughout, as one measurement session would have)
    and returns each link's shape from the slope fit of method ③.

    Args:
        sensors: the layout and error model.
        errors: reading errors from :meth:`Inclinometers.draw`, (n_links, k + 2) for
            every pose alike or (n, n_links, k + 2) one per pose; none when ``None``.
    """

    def __init__(self, sensors: Inclinometers, errors: np.ndarray | None = None) -> None:
        self.sensors = sensors
        self.errors = errors

    def shapes(self, engine: Engine, q: np.ndarray, index: np.ndarray) -> list[Shape]:
        """Estimated shape of every flexible link at joint values ``q`` (n, nv).

        ``index`` (n,) says which of the caller's poses these are (the Newton iteration
        asks for the poses still active), to pick their reading errors.
        """
        state = engine.evaluate(q, sensor_fractions=self.sensors.fractions)
        errors = self.errors
        if errors is not None and errors.ndim == 3:
            errors = errors[index]
        reference, angles, _ = inclinations(engine, state, errors)
        coef = fit_coefficients(self.sensors.fractions, angles - reference[..., None])
        scale = np.stack([state.spans**3, state.spans**2, state.spans], axis=-1)
        k = coef / scale
        return [slope_shape(k[:, index]) for index in range(k.shape[1])]


@dataclass(frozen=True)
class MonteCarlo:
    """Endpoint residuals of sensor-based compensation over noisy measurements.

    Attributes:
        trials: measurements simulated.
        seed: seed of their noise.
        residuals: |compensated − target| of each [m], (trials,).
    """

    trials: int
    seed: int
    residuals: np.ndarray

    def to_dict(self) -> dict[str, object]:
        """The JSON form: mean, 95th percentile and maximum [m]."""
        r = self.residuals
        return {
            "trials": self.trials,
            "seed": self.seed,
            "mean": float(r.mean()),
            "p95": float(np.percentile(r, 95)),
            "max": float(r.max()),
        }


def monte_carlo(
    boom: BoomLike,
    q: np.ndarray,
    sensors: Inclinometers,
    trials: int,
    seed: int,
    method: str = "exact",
    load: Load | None = None,
    frame: str | None = None,
    theory: str = DEFAULT_THEORY,
) -> MonteCarlo:
    """Sensor-based compensation at one pose over ``trials`` noisy measurements at once.

    Each trial draws its own reading errors (seeded; the same draws as one trial after
    the other) and computes the command from its readings; the residual is evaluated
    on the beam model.
    """
    if not 1 <= trials <= MAX_TRIALS:
        raise BoomkitError(f"--trials must be between 1 and {MAX_TRIALS:,}, got {trials}")
    rng = np.random.default_rng(seed)
    engine = boom.engine(load, frame, theory=theory)
    errors = sensors.draw(rng, len(engine.tables), trials)
    residuals = np.empty(trials)
    for start in range(0, trials, 1024):  # in chunks, so that memory stays bounded
        part = errors[start : start + 1024]
        poses = np.repeat(np.asarray(q, dtype=float)[None], part.shape[0], axis=0)
        result = compensate_batch(engine, poses, method, source=SensorSource(sensors, part))
        residuals[start : start + part.shape[0]] = result.residual
    return MonteCarlo(trials=trials, seed=seed, residuals=residuals)


@dataclass(frozen=True)
class SensorReport:
    """Every method's compensation angle at one pose, and the noise's toll (``boomkit sensors``).

    Attributes:
        q: the pose [rad] ([m] for prismatic joints), (nv,).
        sensors: the layout and error model.
        state: the pose state, the model's deflection.
        compensation: the model-based compensation of the pose.
        readings: noise-free readings (with the bias) of every flexible link.
        estimates: every method's compensation angle of every flexible link.
        monte_carlo: sensor-based compensation over noisy measurements; ``None``
            without noise.
    """

    q: np.ndarray
    sensors: Inclinometers
    state: PoseState
    compensation: Compensation
    readings: tuple[LinkReadings, ...]
    estimates: tuple[LinkEstimate, ...]
    monte_carlo: MonteCarlo | None

    def to_dict(self) -> dict[str, Any]:
        """The JSON form (SI units, radians)."""
        return {
            "q": self.q.tolist(),
            "fractions": list(self.sensors.fractions),
            "noise_deg": self.sensors.noise_deg,
            "bias_deg": self.sensors.bias_deg,
            "links": [
                {**e.to_dict(), "readings": r.to_dict()}
                for e, r in zip(self.estimates, self.readings, strict=True)
            ],
            "deviation": self.state.deviation,
            "model_residual": self.compensation.residual,
            "method": self.compensation.method,
            "monte_carlo": None if self.monte_carlo is None else self.monte_carlo.to_dict(),
        }


def report(
    boom: Boom,
    q: np.ndarray,
    sensors: Inclinometers,
    trials: int = 200,
    seed: int = 0,
    method: str = "exact",
    load: Load | None = None,
    frame: str | None = None,
    theory: str = DEFAULT_THEORY,
    allow_large_deflection: bool = False,
) -> SensorReport:
    """Every method's compensation angle from the readings at one pose, and with noise.

    The readings the methods work from are noise-free (but biased, as ``sensors``
    says); with noise, :func:`monte_carlo` compensates from ``trials`` noisy
    measurements.

    Args:
        boom: the boom.
        q: the pose [rad] ([m] for prismatic joints), (nv,), within its limits or not.
        sensors: the layout and error model.
        trials: noisy measurements of the Monte Carlo.
        seed: seed of their noise.
        method: the compensation (``exact`` or ``paper``) of the model and the sensors.
        load: the load case (the URDF masses when ``None``).
        frame: the endpoint frame (the boom's tip when ``None``).
        theory: ``linear`` or ``second-order`` statics.
        allow_large_deflection: compute deflections beyond a quarter of the boom's
            length instead of refusing them.
    """
    state = boom.pose(
        q,
        load=load,
        frame=frame,
        allow_outside_limits=True,
        theory=theory,
        allow_large_deflection=allow_large_deflection,
    )
    comp = compensate(
        boom,
        q,
        method,
        load,
        frame,
        allow_outside_limits=True,
        theory=theory,
        allow_large_deflection=allow_large_deflection,
    )
    noiseless = Inclinometers(fractions=sensors.fractions, bias_deg=sensors.bias_deg)
    readings = read(boom, state, noiseless, noiseless.draw(None, len(boom.flex_links)))
    estimates = tuple(estimate(item, r) for item, r in zip(state.links, readings, strict=True))
    noisy = None
    if sensors.noise_deg > 0:
        noisy = monte_carlo(boom, q, sensors, trials, seed, method, load, frame, theory=theory)
    return SensorReport(
        q=np.asarray(q, dtype=float),
        sensors=sensors,
        state=state,
        compensation=comp,
        readings=readings,
        estimates=estimates,
        monte_carlo=noisy,
    )
