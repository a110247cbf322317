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

import numpy as np

from boomkit.beam import SectionResponse, response, root_reaction
from boomkit.boom import Boom
from boomkit.deflection import LinkDeflection, PoseState, Shape
from boomkit.errors import BoomkitError
from boomkit.model import Load

__all__ = [
    "Inclinometers",
    "LinkEstimate",
    "LinkReadings",
    "SensorLayoutError",
    "SensorSource",
    "estimate",
    "fit_slope",
    "read",
]

#: Largest condition number of the scaled system (25) that a layout may have.
MAX_CONDITION = 1e6


class SensorLayoutError(BoomkitError):
    """An inclinometer layout cannot determine the slope polynomial."""

    def __init__(self, fractions: Sequence[float], reason: str) -> None:
        self.fractions = tuple(fractions)
        layout = ", ".join(f"{f:g}" for f in self.fractions)
        super().__init__(
            f"inclinometer layout at fractions ({layout}) of the span: {reason}; use three or "
            "more distinct positions away from the joint, e.g. 0.33 0.67 1.0"
        )


def _check_layout(fractions: Sequence[float]) -> None:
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

    fractions: tuple[float, ...] = (1.0 / 3.0, 2.0 / 3.0, 1.0)
    noise_deg: float = 0.0
    bias_deg: float = 0.0

    def __post_init__(self) -> None:
        object.__setattr__(self, "fractions", tuple(float(f) for f in self.fractions))
        _check_layout(self.fractions)
        for name in ("noise_deg", "bias_deg"):
            value = getattr(self, name)
            if not math.isfinite(value) or (name == "noise_deg" and value < 0):
                raise BoomkitError(f"{name} must be a finite number ≥ 0, got {value!r}")

    def draw(self, rng: np.random.Generator | None, n_links: int) -> np.ndarray:
        """Reading errors [rad] of one measurement: (n_links, reference + sensors + tip)."""
        shape = (n_links, len(self.fractions) + 2)
        noise = np.zeros(shape)
        if self.noise_deg > 0:
            if rng is None:
                raise BoomkitError("noisy inclinometers need a random generator (give a seed)")
            noise = rng.normal(0.0, math.radians(self.noise_deg), size=shape)
        noise[:, 1:] += math.radians(self.bias_deg)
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


def _inclination(tangent: np.ndarray, axis: np.ndarray, up: np.ndarray) -> np.ndarray:
    """Angle about ``axis`` from the horizontal to each tangent, in [rad]."""
    horizontal = np.cross(up, axis)
    horizontal = horizontal / np.linalg.norm(horizontal)
    return np.arctan2(np.cross(horizontal, tangent) @ axis, tangent @ horizontal)


def read(
    boom: Boom, state: PoseState, sensors: Inclinometers, errors: np.ndarray | None = None
) -> tuple[LinkReadings, ...]:
    """Simulated readings of every flexible link's inclinometers at ``state``.

    Args:
        boom: the boom.
        state: the pose state (its deflected centrelines are what the sensors see).
        sensors: the layout.
        errors: reading errors from :meth:`Inclinometers.draw`; none when ``None``.

    Raises:
        BoomkitError: a link's joint axis is not horizontal, so gravity defines no
            inclination about it.
    """
    case = boom.case(state.load, state.frame).statics
    up = -case.gravity / np.linalg.norm(case.gravity)
    out = []
    for k, (flex, item) in enumerate(zip(boom.flex_links, state.links, strict=True)):
        axis = state.oMi_deflected[item.joint_id][:3, :3] @ flex.joint_axis
        if abs(axis @ up) > 1e-6:
            tilt = math.degrees(math.asin(min(1.0, abs(axis @ up))))
            raise BoomkitError(
                f"inclinometers on link '{flex.name}' need a horizontal joint axis; "
                f"joint '{flex.joint_name}' is {tilt:.1f}° off the horizontal at this pose"
            )
        x = np.concatenate([[0.0], np.asarray(sensors.fractions) * flex.length, [flex.length]])
        _, tangents = boom.centreline(state, flex.name, x)
        angles = _inclination(tangents, axis, up)
        if errors is not None:
            angles = angles + errors[k]
        out.append(
            LinkReadings(
                link=flex.name,
                length=flex.length,
                positions=x[1:-1],
                reference=float(angles[0]),
                angles=angles[1:-1],
                tip_angle=float(angles[-1]),
            )
        )
    return tuple(out)


def fit_slope(positions: np.ndarray, gamma: np.ndarray, length: float) -> np.ndarray:
    """Coefficients (k₁, k₂, k₃) of tan γ(x) = k₁x³ + k₂x² + k₃x, equation (25).

    Solved for three sensors, in the least-squares sense for more; columns are
    scaled by the span so that the system's conditioning does not depend on units.
    """
    _check_layout(np.asarray(positions) / length)
    f = np.asarray(positions) / length
    a = np.column_stack([f**3, f**2, f])
    c, *_ = np.linalg.lstsq(a, np.tan(gamma), rcond=None)
    return c / np.array([length**3, length**2, length])


def slope_shape(k: np.ndarray) -> Shape:
    """The luffing-plane shape whose slope is tan γ(x) = k₁x³ + k₂x² + k₃x."""

    def shape(x: np.ndarray) -> SectionResponse:
        x = np.atleast_1d(np.asarray(x, dtype=float))
        v = k[0] * x**4 / 4 + k[1] * x**3 / 3 + k[2] * x**2 / 2
        slope = k[0] * x**3 + k[1] * x**2 + k[2] * x
        zeros = np.zeros_like(x)
        return SectionResponse(
            x=x,
            displacement=np.column_stack([zeros, v, zeros]),
            rotation=np.column_stack([zeros, zeros, np.arctan(slope)]),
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
        boom: the boom.
        sensors: the layout and error model.
        errors: reading errors from :meth:`Inclinometers.draw`; none when ``None``.
    """

    def __init__(
        self, boom: Boom, sensors: Inclinometers, errors: np.ndarray | None = None
    ) -> None:
        self.boom = boom
        self.sensors = sensors
        self.errors = errors

    def shapes(self, q: np.ndarray, load: Load | None, frame: str | None) -> list[Shape]:
        """Estimated shape of every flexible link at joint values ``q``."""
        state = self.boom.pose(q, load=load, frame=frame, allow_outside_limits=True)
        readings = read(self.boom, state, self.sensors, self.errors)
        return [slope_shape(fit_slope(r.positions, r.gamma, r.length)) for r in readings]
