"""Euler–Bernoulli cantilever: deflection, slope, axial shortening and twist.

Pure numpy: this module knows nothing of Pinocchio, URDF or viewers. A beam lies
along the local x axis from the clamp at x = 0 to the free end at x = L. Local y and
z are its transverse axes: bending in the x–y plane (deflection v along y, rotation
about z) uses ``EI``; bending in the x–z plane (deflection w along z, rotation about
y) uses ``EI_lateral``; ``EA`` gives axial stretch and ``GJ`` twist about x. Any of
them may be ``inf`` (rigid in that sense).

Small-deflection linear theory: loads are given in the undeformed beam frame and the
responses superpose. Every formula is the closed form obtained by integrating the
bending moment of the loads outboard of a section twice, with v(0) = v'(0) = 0:

* uniform load q over [0, L]: v = q x²(6L² − 4Lx + x²)/(24 EI);
* load rising linearly from 0 at the root to Δ at the tip:
  v = Δ (L³x² − L²x³/2 + x⁵/20)/(6 L EI), tip 11ΔL⁴/(120 EI);
* point force P at a: v = P x²(3a − x)/(6 EI) for x ≤ a, P a²(3x − a)/(6 EI) beyond;
* point moment M (positive when it turns the beam towards +v) at a:
  v = M x²/(2 EI) for x ≤ a, M a(2x − a)/(2 EI) beyond.

The internal forces of a section (:func:`internal_forces`) are the resultant and the
moment about the section's centre of the loads outboard of it (equilibrium of the part
from x to L): N the axial part of the resultant (tension positive), M its moment about
local z (the ``EI`` axis) and M_lateral about local y (the ``EI_lateral`` axis).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import NamedTuple

import numpy as np

from boomkit.errors import LoadError

__all__ = [
    "BeamStiffness",
    "CantileverLoad",
    "ForcePolynomials",
    "OutboardSums",
    "SectionForces",
    "SectionResponse",
    "response",
    "response_batch",
    "root_reaction",
    "force_polynomials",
    "internal_forces",
    "outboard_sums",
    "section_forces",
    "tip_response",
]


@dataclass(frozen=True)
class BeamStiffness:
    """Section stiffnesses of a straight, uniform beam.

    Attributes:
        EI: bending stiffness about local z (deflection along y) in [N·m²].
        EI_lateral: bending stiffness about local y (deflection along z) in [N·m²].
        EA: axial stiffness in [N]; ``inf`` for an inextensible beam.
        GJ: torsional stiffness in [N·m²]; ``inf`` for no twist.
    """

    EI: float
    EI_lateral: float
    EA: float = float("inf")
    GJ: float = float("inf")

    def __post_init__(self) -> None:
        for name in ("EI", "EI_lateral", "EA", "GJ"):
            value = getattr(self, name)
            if not (isinstance(value, int | float) and value > 0 and not np.isnan(value)):
                raise LoadError(f"{name} must be a positive number, got {value!r}")

    def response_batch(
        self,
        length: float | np.ndarray,
        q_root: np.ndarray,
        q_tip: np.ndarray,
        forces: np.ndarray,
        force_positions: np.ndarray,
        moments: np.ndarray,
        moment_positions: np.ndarray,
        x: np.ndarray,
        ramps: np.ndarray | None = None,
        ramp_positions: np.ndarray | None = None,
    ) -> tuple[np.ndarray, np.ndarray]:
        """This section model's responses: :func:`response_batch`, the closed forms.

        Ramp loads (``ramps`` (..., r, 3) [N/m²] from ``ramp_positions`` (..., r) [m],
        see :mod:`boomkit.sections`) are integrated as on a constant section
        (:func:`boomkit.sections.tapered_response_batch`) and added.
        """
        disp, rot = response_batch(
            self, length, q_root, q_tip, forces, force_positions, moments, moment_positions, x
        )
        if ramps is not None and ramp_positions is not None and ramps.shape[-2]:
            from boomkit.sections import tapered_response_batch  # noqa: PLC0415 (cycle)

            zero = np.zeros_like(q_root)
            none3, none = forces[..., :0, :], force_positions[..., :0]
            d, r = tapered_response_batch(
                self, length, zero, zero, none3, none, none3, none, x, ramps, ramp_positions
            )
            disp, rot = disp + d, rot + r
        return disp, rot


def _vec3(value: object, name: str) -> np.ndarray:
    arr = np.asarray(value, dtype=float)
    if arr.reshape(-1).shape != (3,):
        raise LoadError(f"{name} must have 3 components, got shape {arr.shape}")
    arr = arr.reshape(-1)
    return arr


def _points(forces: object, positions: object, name: str) -> tuple[np.ndarray, np.ndarray]:
    f = np.asarray(forces, dtype=float).reshape(-1, 3)
    a = np.asarray(positions, dtype=float).reshape(-1)
    if f.shape[0] != a.shape[0]:
        raise LoadError(f"{name}: {f.shape[0]} vectors but {a.shape[0]} positions")
    return f, a


@dataclass(frozen=True)
class CantileverLoad:
    """Loads on a cantilever, all in the beam's local frame (x along the beam).

    Attributes:
        length: span L from clamp to free end in [m].
        q_root: distributed load per unit length at x = 0 in [N/m], (3,).
        q_tip: distributed load per unit length at x = L in [N/m], (3,); the load
            varies linearly in between.
        forces: point forces in [N], (k, 3).
        force_positions: where each point force acts, x in [0, L] in [m], (k,).
        moments: point moments in [N·m], (m, 3).
        moment_positions: where each point moment acts, x in [0, L] in [m], (m,).
        ramps: ramp loads c·(x − r)₊ per length in [N/m²], (r, 3), added to the linear
            load from their starts to the tip (a piecewise-linear distributed load).
        ramp_positions: where each ramp starts, r in [0, L] in [m], (r,).
    """

    length: float
    q_root: np.ndarray = field(default_factory=lambda: np.zeros(3))
    q_tip: np.ndarray = field(default_factory=lambda: np.zeros(3))
    forces: np.ndarray = field(default_factory=lambda: np.zeros((0, 3)))
    force_positions: np.ndarray = field(default_factory=lambda: np.zeros(0))
    moments: np.ndarray = field(default_factory=lambda: np.zeros((0, 3)))
    moment_positions: np.ndarray = field(default_factory=lambda: np.zeros(0))
    ramps: np.ndarray = field(default_factory=lambda: np.zeros((0, 3)))
    ramp_positions: np.ndarray = field(default_factory=lambda: np.zeros(0))

    def __post_init__(self) -> None:
        if not (np.isfinite(self.length) and self.length > 0):
            raise LoadError(f"beam length must be positive and finite, got {self.length!r} m")
        object.__setattr__(self, "q_root", _vec3(self.q_root, "q_root"))
        object.__setattr__(self, "q_tip", _vec3(self.q_tip, "q_tip"))
        f, a = _points(self.forces, self.force_positions, "forces")
        m, b = _points(self.moments, self.moment_positions, "moments")
        c, r = _points(self.ramps, self.ramp_positions, "ramps")
        for pos, name in ((a, "force_positions"), (b, "moment_positions"), (r, "ramp_positions")):
            if np.any(pos < -1e-9 * self.length) or np.any(pos > self.length * (1 + 1e-9)):
                raise LoadError(f"{name} must lie in [0, {self.length:.6g}] m, got {pos}")
        for arr, name in ((f, "forces"), (m, "moments"), (self.q_root, "q_root"), (c, "ramps")):
            if not np.all(np.isfinite(arr)):
                raise LoadError(f"{name} must be finite, got {arr}")
        object.__setattr__(self, "forces", f)
        object.__setattr__(self, "force_positions", np.clip(a, 0.0, self.length))
        object.__setattr__(self, "moments", m)
        object.__setattr__(self, "moment_positions", np.clip(b, 0.0, self.length))
        object.__setattr__(self, "ramps", c)
        object.__setattr__(self, "ramp_positions", np.clip(r, 0.0, self.length))

    @classmethod
    def trusted(cls, **fields: object) -> CantileverLoad:
        """A load built from arrays that are already checked, shaped and in range.

        For the engine's own results: the checks of the constructor are for loads a
        user writes, and cost more than the physics of one pose.
        """
        out = object.__new__(cls)
        fields.setdefault("ramps", np.zeros((0, 3)))
        fields.setdefault("ramp_positions", np.zeros(0))
        for name, value in fields.items():
            object.__setattr__(out, name, value)
        return out


@dataclass(frozen=True)
class SectionResponse:
    """Displacement and rotation of beam sections, in the beam's local frame.

    Attributes:
        x: section positions along the undeformed beam in [m], (n,).
        displacement: (u, v, w) of each section's centre in [m], (n, 3).
        rotation: small rotation vector of each section in [rad], (n, 3): twist
            about x, −w' about y, v' about z.
    """

    x: np.ndarray
    displacement: np.ndarray
    rotation: np.ndarray

    def __post_init__(self) -> None:
        n = np.shape(self.x)[0]
        if np.shape(self.displacement) != (n, 3) or np.shape(self.rotation) != (n, 3):
            raise ValueError(
                f"SectionResponse: x has {n} sections but displacement is "
                f"{np.shape(self.displacement)} and rotation {np.shape(self.rotation)}"
            )


def _plane(
    x: np.ndarray,
    length: float | np.ndarray,
    stiffness: float,
    q0: np.ndarray,
    q1: np.ndarray,
    p: np.ndarray,
    a: np.ndarray,
    m: np.ndarray,
    b: np.ndarray,
) -> tuple[np.ndarray, np.ndarray]:
    """Deflection and slope in one bending plane (closed forms of the module docstring).

    Every argument may carry the same leading batch shape: x (..., s), q0 and q1
    (...,), p and a (..., k), m and b (..., j).
    """
    if np.isinf(stiffness):
        return np.zeros_like(x), np.zeros_like(x)
    L = length
    q0 = np.asarray(q0)[..., None]
    dq = np.asarray(q1)[..., None] - q0
    x2 = x * x
    v = q0 * x2 * (6 * L * L - 4 * L * x + x2) / 24.0
    s = q0 * x * (3 * L * L - 3 * L * x + x2) / 6.0
    v = v + dq * (L**3 * x2 - L * L * x2 * x / 2.0 + x2 * x2 * x / 20.0) / (6.0 * L)
    s = s + dq * (2 * L**3 * x - 1.5 * L * L * x2 + x2 * x2 / 4.0) / (6.0 * L)
    if p.shape[-1]:
        xs, aa, pp = x[..., :, None], a[..., None, :], p[..., None, :]
        xm = np.minimum(xs, aa)
        v = v + (pp * (xm * xm * (3 * aa - xm) / 6.0 + (xs - xm) * aa * aa / 2.0)).sum(-1)
        s = s + (pp * xm * (2 * aa - xm) / 2.0).sum(-1)
    if m.shape[-1]:
        xs, bb, mm = x[..., :, None], b[..., None, :], m[..., None, :]
        xm = np.minimum(xs, bb)
        v = v + (mm * (xm * xm / 2.0 + (xs - xm) * xm)).sum(-1)
        s = s + (mm * xm).sum(-1)
    return v / stiffness, s / stiffness


def _axial(
    x: np.ndarray,
    length: float | np.ndarray,
    stiffness: float,
    q0: np.ndarray,
    q1: np.ndarray,
    p: np.ndarray,
    a: np.ndarray,
) -> np.ndarray:
    """Axial displacement u(x) = ∫₀ˣ N/EA, N the tension from the loads outboard."""
    if np.isinf(stiffness):
        return np.zeros_like(x)
    L = length
    q0 = np.asarray(q0)[..., None]
    dq = np.asarray(q1)[..., None] - q0
    u = q0 * (L * x - x * x / 2.0) + dq * (L * L * x - x**3 / 3.0) / (2.0 * L)
    if p.shape[-1]:
        u = u + (p[..., None, :] * np.minimum(x[..., :, None], a[..., None, :])).sum(-1)
    return u / stiffness


def response_batch(
    stiffness: BeamStiffness,
    length: float | np.ndarray,
    q_root: np.ndarray,
    q_tip: np.ndarray,
    forces: np.ndarray,
    force_positions: np.ndarray,
    moments: np.ndarray,
    moment_positions: np.ndarray,
    x: np.ndarray,
) -> tuple[np.ndarray, np.ndarray]:
    """Section displacements and rotations of many load cases of one cantilever at once.

    The same closed forms as :func:`response`, unchecked, for a leading batch shape
    (...): q_root and q_tip (..., 3) [N/m], forces (..., k, 3) [N] at force_positions
    (..., k) [m], moments (..., j, 3) [N·m] at moment_positions (..., j) [m], sections
    x (..., s) [m] in [0, L].

    Returns:
        Displacement [m] and rotation vector [rad] of each section, both (..., s, 3).
    """
    f, a, m, b = forces, force_positions, moments, moment_positions
    L = length
    v, dv = _plane(x, L, stiffness.EI, q_root[..., 1], q_tip[..., 1], f[..., 1], a, m[..., 2], b)
    w, dw = _plane(
        x, L, stiffness.EI_lateral, q_root[..., 2], q_tip[..., 2], f[..., 2], a, -m[..., 1], b
    )
    u = _axial(x, L, stiffness.EA, q_root[..., 0], q_tip[..., 0], f[..., 0], a)
    if np.isinf(stiffness.GJ) or m.shape[-2] == 0:
        twist = np.zeros_like(x)
    else:
        twist = (m[..., None, :, 0] * np.minimum(x[..., :, None], b[..., None, :])).sum(-1)
        twist = twist / stiffness.GJ
    return np.stack([u, v, w], axis=-1), np.stack([twist, -dw, dv], axis=-1)


def response(stiffness: BeamStiffness, load: CantileverLoad, x: object) -> SectionResponse:
    """Displacement and rotation of the sections at ``x`` of a loaded cantilever.

    Args:
        stiffness: section stiffnesses.
        load: the loads, in the beam frame.
        x: section positions in [m], scalar or (n,), each in [0, L].

    Returns:
        The sections' displacements [m] and small rotation vectors [rad].
    """
    xs = np.atleast_1d(np.asarray(x, dtype=float))
    L = load.length
    if np.any(xs < -1e-9 * L) or np.any(xs > L * (1 + 1e-9)):
        raise LoadError(f"section positions must lie in [0, {L:.6g}] m, got {xs}")
    xs = np.clip(xs, 0.0, L)
    disp, rot = stiffness.response_batch(
        L,
        load.q_root,
        load.q_tip,
        load.forces,
        load.force_positions,
        load.moments,
        load.moment_positions,
        xs,
        load.ramps,
        load.ramp_positions,
    )
    return SectionResponse(x=xs, displacement=disp, rotation=rot)


def tip_response(stiffness: BeamStiffness, load: CantileverLoad) -> tuple[np.ndarray, np.ndarray]:
    """Tip displacement [m] and tip rotation vector [rad] of a cantilever, beam frame."""
    r = response(stiffness, load, load.length)
    return r.displacement[0], r.rotation[0]


def root_reaction(load: CantileverLoad) -> tuple[np.ndarray, np.ndarray]:
    """Force [N] and moment [N·m] about x = 0 that the clamp exerts on the beam.

    Equilibrium of the whole beam: the reaction balances the resultant of every load.
    """
    L = load.length
    q0, q1 = load.q_root, load.q_tip
    total = L * (q0 + q1) / 2.0 + load.forces.sum(0)
    # First moment of a linear load about the root: L²(q0 + 2 q1)/6 acting along x.
    lever = L * L * (q0 + 2.0 * q1) / 6.0
    ex = np.array([1.0, 0.0, 0.0])
    moment = np.cross(ex, lever) + load.moments.sum(0)
    if load.forces.size:
        moment = moment + np.cross(load.force_positions[:, None] * ex, load.forces).sum(0)
    if load.ramps.size:
        # A ramp c·(x − r)₊ carries c (L − r)²/2 with its centre at r + 2 (L − r)/3.
        span = L - load.ramp_positions[:, None]
        ramp = load.ramps * span * span / 2.0
        total = total + ramp.sum(0)
        centre = (load.ramp_positions[:, None] + 2.0 * span / 3.0) * ex
        moment = moment + np.cross(centre, ramp).sum(0)
    return -total, -moment


class SectionForces(NamedTuple):
    """The internal forces of beam sections: the loads outboard of each, beam frame.

    Attributes:
        force: resultant of the loads from the section to the free end [N], (..., s, 3).
        moment: their moment about the section's centre [N·m], (..., s, 3).
    """

    force: np.ndarray
    moment: np.ndarray

    @property
    def N(self) -> np.ndarray:
        """Axial force, tension positive [N], (..., s)."""
        return self.force[..., 0]

    @property
    def M(self) -> np.ndarray:
        """Bending moment about local z, the ``EI`` (luffing) axis [N·m], (..., s)."""
        return self.moment[..., 2]

    @property
    def M_lateral(self) -> np.ndarray:
        """Bending moment about local y, the ``EI_lateral`` axis [N·m], (..., s)."""
        return self.moment[..., 1]

    @property
    def torsion(self) -> np.ndarray:
        """Twisting moment about the span axis [N·m], (..., s)."""
        return self.moment[..., 0]


class OutboardSums(NamedTuple):
    """The point loads outboard of sections, summed: what their internal forces need.

    Attributes:
        force: Σ F_j [N], (..., s, 3).
        first_moment: Σ a_j F_j [N·m], (..., s, 3).
        moment: Σ M_j [N·m], (..., s, 3).
    """

    force: np.ndarray
    first_moment: np.ndarray
    moment: np.ndarray


def _along_x(v: np.ndarray, out: np.ndarray) -> None:
    """e_x × v into ``out`` (v broadcast to its shape), (..., 3)."""
    out[..., 0] = 0.0
    np.negative(v[..., 2], out=out[..., 1])
    out[..., 2] = v[..., 1]


def outboard_sums(
    force_mask: np.ndarray,
    forces: np.ndarray,
    force_positions: np.ndarray,
    moment_mask: np.ndarray,
    moments: np.ndarray,
) -> OutboardSums:
    """The point loads that are outboard of each section, summed.

    Args:
        force_mask: whether force j is outboard of section i, (..., s, k) bool.
        forces: point forces [N], (..., k, 3).
        force_positions: where they act [m], (..., k).
        moment_mask: whether moment j is outboard of section i, (..., s, j) bool.
        moments: point moments [N·m], (..., j, 3).
    """
    fm = force_mask.astype(float)
    total = fm @ forces
    first = fm @ (force_positions[..., None] * forces)
    return OutboardSums(total, first, moment_mask.astype(float) @ moments)


class ForcePolynomials(NamedTuple):
    """Internal forces of sections as polynomials in x, where no point load lies between.

    Attributes:
        force: coefficients of x⁰, x¹, x² of the outboard resultant [N/mᵏ], (..., 3, 3).
        moment: coefficients of x⁰ … x³ of its moment about the section [N·m/mᵏ],
            (..., 4, 3).
    """

    force: np.ndarray
    moment: np.ndarray

    def at(self, x: np.ndarray) -> SectionForces:
        """The forces at sections ``x`` [m], (...) (by Horner's rule)."""
        xs = x[..., None]
        f, m = self.force, self.moment
        force = f[..., 0, :] + xs * (f[..., 1, :] + xs * f[..., 2, :])
        moment = m[..., 0, :] + xs * (m[..., 1, :] + xs * (m[..., 2, :] + xs * m[..., 3, :]))
        return SectionForces(force, moment)


def force_polynomials(
    length: float | np.ndarray, q_root: np.ndarray, q_tip: np.ndarray, sums: OutboardSums
) -> ForcePolynomials:
    """The internal forces of sections whose outboard point loads are ``sums``, in powers of x.

    A point force F at a outboard of x adds F and (a − x) e_x × F; the load rising
    linearly from q0 at the root to q1 = q0 + Δq at the tip adds, from x to L,
    ∫q = q0 (L − x) + Δq (L² − x²)/(2L) and e_x × [q0 (L − x)²/2 + Δq (L − x)²(2L + x)/(6L)],
    (L − x)²(2L + x) = 2L³ − 3L²x + x³.

    Args:
        length: span L [m], scalar or (...,).
        q_root: load per length at the root [N/m], (..., 3).
        q_tip: at the tip [N/m], (..., 3).
        sums: the outboard point loads (:func:`outboard_sums`), (..., s, 3) each.

    Returns:
        The polynomials of every section's interval, (..., s, powers, 3).
    """
    L = np.asarray(length, dtype=float)[..., None, None]
    # A line load per section (ramps folded in, :func:`fold_ramps`) or one per span.
    per_section = q_root.ndim == sums.force.ndim
    q0 = q_root if per_section else q_root[..., None, :]
    dq = (q_tip if per_section else q_tip[..., None, :]) - q0
    qL, dqL = q0 * L, dq * (L / 2.0)
    shape = np.broadcast(sums.force, sums.first_moment, sums.moment, q0, L).shape
    # Written into place: the same elementwise arithmetic as stacking the terms.
    force = np.empty((*shape[:-1], 3, 3))
    force[..., 0, :] = sums.force + qL + dqL
    np.negative(q0, out=force[..., 1, :])
    force[..., 2, :] = -dq / (2.0 * L)
    moment = np.empty((*shape[:-1], 4, 3))
    _along_x(sums.first_moment + q0 * (L * L / 2.0) + dq * (L * L / 3.0), moment[..., 0, :])
    moment[..., 0, :] += sums.moment
    _along_x(-sums.force - qL - dqL, moment[..., 1, :])
    _along_x(q0 / 2.0, moment[..., 2, :])
    _along_x(dq / (6.0 * L), moment[..., 3, :])
    return ForcePolynomials(force, moment)


def fold_ramps(
    length: float | np.ndarray,
    q_root: np.ndarray,
    q_tip: np.ndarray,
    sums: OutboardSums,
    ramps: np.ndarray,
    ramp_positions: np.ndarray,
    x: np.ndarray,
) -> tuple[np.ndarray, np.ndarray, OutboardSums]:
    """Ramp loads c·(ξ − r)₊ folded into each section's line load and outboard sums.

    For the sections ``x`` of an interval that no ramp starts inside: a ramp that has
    started (r ≤ x) is, from x to the tip, the linear load −c r + c ξ, i.e. the span
    load rising from −c r at the root to c (L − r) at the tip; a ramp still ahead
    (r > x) acts on the section as its resultant c (L − r)²/2 at its centre
    r + 2 (L − r)/3, a point force beyond x.

    Args:
        length: span L [m], scalar or (...,).
        q_root: line load at the root [N/m], (..., 3).
        q_tip: at the tip [N/m], (..., 3).
        sums: the outboard point loads of each section, (..., s, 3) each.
        ramps: the ramps' slopes c [N/m²], (..., r, 3).
        ramp_positions: where they start [m], (..., r).
        x: the sections (or the starts of their intervals) [m], (..., s).

    Returns:
        The line load at the root and the tip of each section [N/m], (..., s, 3) each,
        and the outboard sums with the ramps ahead added.
    """
    L = np.asarray(length, dtype=float)[..., None, None]
    r = ramp_positions[..., None, :]  # (..., 1, r)
    started = (r <= np.asarray(x)[..., :, None]).astype(float)  # (..., s, r)
    starts = ramp_positions[..., :, None]  # (..., r, 1)
    span = L[..., 0, None] - starts  # (..., r, 1)
    q0 = q_root[..., None, :] + started @ (-starts * ramps)
    q1 = q_tip[..., None, :] + started @ (span * ramps)
    resultant = ramps * span * span / 2.0
    centre = starts + 2.0 * span / 3.0
    ahead = 1.0 - started
    return (
        q0,
        q1,
        OutboardSums(
            sums.force + ahead @ resultant,
            sums.first_moment + ahead @ (centre * resultant),
            sums.moment,
        ),
    )


def section_forces(
    x: np.ndarray,
    length: float | np.ndarray,
    q_root: np.ndarray,
    q_tip: np.ndarray,
    sums: OutboardSums,
) -> SectionForces:
    """Internal forces at sections ``x`` from the outboard point loads' sums and the line load.

    Args:
        x: section positions [m], (..., s).
        length: span L [m], scalar or (...,).
        q_root: load per length at the root [N/m], (..., 3).
        q_tip: at the tip [N/m], (..., 3).
        sums: the outboard point loads of each section (:func:`outboard_sums`).
    """
    return force_polynomials(length, q_root, q_tip, sums).at(x)


def internal_forces(
    length: float | np.ndarray,
    q_root: np.ndarray,
    q_tip: np.ndarray,
    forces: np.ndarray,
    force_positions: np.ndarray,
    moments: np.ndarray,
    moment_positions: np.ndarray,
    x: np.ndarray,
    inclusive: bool = True,
    ramps: np.ndarray | None = None,
    ramp_positions: np.ndarray | None = None,
) -> SectionForces:
    """Axial force and bending moments of the sections at ``x`` of loaded cantilevers.

    The loads as in :func:`response_batch`, for a leading batch shape (...). Shear and
    torsion come along in :attr:`SectionForces.force` and ``moment``.

    Args:
        length: span L [m], scalar or (...,).
        q_root: line load at the root [N/m], (..., 3).
        q_tip: line load at the tip [N/m], (..., 3), linear in between.
        forces: point forces [N], (..., k, 3).
        force_positions: where they act [m], (..., k).
        moments: point moments [N·m], (..., j, 3).
        moment_positions: where they act [m], (..., j).
        x: the sections [m], (..., s).
        inclusive: a point load exactly at a section counts as outboard of it (the
            section just inboard of the load, as the clamp at x = 0 sees every load);
            ``False`` gives the section just outboard of it.
        ramps: ramp loads c·(x − r)₊ [N/m²], (..., r, 3), added to the line load.
        ramp_positions: where they start [m], (..., r).

    Returns:
        The internal forces; at x = 0 (inclusive) minus :func:`root_reaction`.
    """
    xs = np.asarray(x, dtype=float)[..., :, None]
    a = np.asarray(force_positions, dtype=float)[..., None, :]
    b = np.asarray(moment_positions, dtype=float)[..., None, :]
    fmask, mmask = (a >= xs, b >= xs) if inclusive else (a > xs, b > xs)
    sums = outboard_sums(fmask, forces, force_positions, mmask, moments)
    xs = np.asarray(x, dtype=float)
    if ramps is not None and ramp_positions is not None and ramps.shape[-2]:
        q_root, q_tip, sums = fold_ramps(length, q_root, q_tip, sums, ramps, ramp_positions, xs)
    return section_forces(xs, length, q_root, q_tip, sums)
