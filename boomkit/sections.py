"""Section models of a cantilever: uniform (closed forms) and tapered (piecewise linear).

Pure numpy, like :mod:`boomkit.beam`. A section model answers one question, with the
call of :func:`boomkit.beam.response_batch`: the displacements and rotations of the
sections ``x`` of a cantilever under distributed loads, point forces and point moments
(and, here, ramp loads). :class:`~boomkit.beam.BeamStiffness` is the uniform model (its
closed forms stay the path of every uniform link, bit for bit);
:class:`TaperedStiffness` is a beam whose ``EI``, ``EI_lateral``, ``EA`` and ``GJ`` each
vary linearly between stations given as fractions of the span (held beyond the first
and last station), so that a telescopic span's stations move with it.

Tapered theory, with x = L φ and ξ = L f: every response is an integral of the section
forces of the outboard loads over the stiffness,

* bending: v(x) = ∫₀ˣ (x − ξ) M(ξ)/EI(ξ) dξ, v′(x) = ∫₀ˣ M(ξ)/EI(ξ) dξ;
* stretch u(x) = ∫₀ˣ N(ξ)/EA(ξ) dξ and twist ϑ(x) = ∫₀ˣ T(ξ)/GJ(ξ) dξ,

and for point loads, linear distributed loads and ramps the section forces are
polynomials in ξ of degree ≤ 3 between load points, so everything reduces to the
moment integrals Ĉₖ(φ) = ∫₀^φ fᵏ / S(f) df (k ≤ 4) of the compliance 1/S of each
stiffness S. Those are integrated **numerically**, by 8-point Gauss–Legendre on pieces of
the station segments short enough that S changes by at most the factor
:data:`PIECE_RATIO` over each: the integrand fᵏ/(a + b f) is then analytic in a Bernstein
ellipse of parameter ≥ 9.9 around each piece, so the quadrature error is below 10⁻¹⁵
relative — far below the 10⁻⁶ asked for (and exact for a constant stiffness, whose
integrand is a polynomial of degree ≤ 4). Closed forms with logarithms exist but lose
all their digits to cancellation as the taper vanishes.

A ramp load is c·(ξ − r)₊ per length [N/m per m] from r to the tip: with the linear
load q_root → q_tip it represents any piecewise-linear distributed load (an own weight
following a piecewise-linear area, :func:`boomkit.link_loads.line_load`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from boomkit.beam import BeamStiffness
from boomkit.model import BeamSpec

__all__ = [
    "PIECE_RATIO",
    "STIFFNESS_KEYS",
    "Compliance",
    "TaperedStiffness",
    "section_model",
    "tapered_response_batch",
]

#: Largest ratio of a stiffness over one quadrature piece (see the module docstring).
PIECE_RATIO = 1.5
_GAUSS_T, _GAUSS_W = np.polynomial.legendre.leggauss(8)
_GAUSS_T, _GAUSS_W = (_GAUSS_T + 1.0) / 2.0, _GAUSS_W / 2.0


@dataclass(frozen=True)
class Compliance:
    """The moment integrals Ĉₖ(φ) = ∫₀^φ fᵏ/S(f) df of one piecewise-linear stiffness S.

    Args:
        at: station fractions, increasing, in [0, 1], (m,).
        values: the stiffness at each [N·m², N], (m,), positive; S is held beyond the
            first and last station. One station (or equal values) is a constant.
        order: the highest power k wanted.
    """

    at: np.ndarray
    values: np.ndarray
    order: int
    rigid: bool = field(init=False)
    constant: float = field(init=False)
    #: Piece starts (fractions) and the stiffness at each start and its slope [per fraction].
    starts: np.ndarray = field(init=False, repr=False)
    s0: np.ndarray = field(init=False, repr=False)
    slope: np.ndarray = field(init=False, repr=False)
    #: Ĉₖ at every piece start, (pieces, order + 1).
    cumulative: np.ndarray = field(init=False, repr=False)

    def __post_init__(self) -> None:
        at = np.asarray(self.at, dtype=float).reshape(-1)
        values = np.asarray(self.values, dtype=float).reshape(-1)
        object.__setattr__(self, "rigid", bool(np.all(np.isinf(values))))
        uniform = bool(np.all(values == values[0]))
        object.__setattr__(self, "constant", float(values[0]) if uniform else math.nan)
        if self.rigid or uniform:
            return
        if np.any(np.isinf(values)):
            raise ValueError("a stiffness given by stations is either rigid everywhere or finite")
        knots = np.unique(np.concatenate([[0.0], at, [1.0]]))
        s_knots = np.interp(knots, at, values)
        starts: list[float] = []
        s0: list[float] = []
        slope: list[float] = []
        for f0, f1, e0, e1 in zip(knots[:-1], knots[1:], s_knots[:-1], s_knots[1:], strict=True):
            ratio = max(e0, e1) / min(e0, e1)
            pieces = max(1, math.ceil(math.log(ratio) / math.log(PIECE_RATIO) - 1e-12))
            b = (e1 - e0) / (f1 - f0)
            # Geometric steps in S: every piece has the same ratio, ≤ PIECE_RATIO.
            if b == 0.0:
                cuts = np.linspace(f0, f1, pieces + 1)[:-1]
            else:
                cuts = f0 + (e0 * (e1 / e0) ** (np.arange(pieces) / pieces) - e0) / b
            starts.extend(cuts)
            s0.extend(e0 + b * (cuts - f0))
            slope.extend([b] * pieces)
        starts_a, s0_a, slope_a = np.array(starts), np.array(s0), np.array(slope)
        ends = np.append(starts_a[1:], 1.0)
        pieces_int = self._piece(starts_a, s0_a, slope_a, starts_a, ends)
        cumulative = np.concatenate([np.zeros((1, self.order + 1)), np.cumsum(pieces_int, 0)])
        object.__setattr__(self, "starts", starts_a)
        object.__setattr__(self, "s0", s0_a)
        object.__setattr__(self, "slope", slope_a)
        object.__setattr__(self, "cumulative", cumulative[:-1])

    def _piece(
        self,
        start: np.ndarray,
        s0: np.ndarray,
        slope: np.ndarray,
        lo: np.ndarray,
        hi: np.ndarray,
    ) -> np.ndarray:
        """∫_lo^hi fᵏ/S(f) df on one piece each (S = s0 + slope (f − start)), (..., order + 1)."""
        f = lo[..., None] + (hi - lo)[..., None] * _GAUSS_T  # (..., 8)
        w = (
            (hi - lo)[..., None]
            * _GAUSS_W
            / (s0[..., None] + slope[..., None] * (f - start[..., None]))
        )
        powers = f[..., None, :] ** np.arange(self.order + 1)[:, None]  # (..., k, 8)
        return (powers * w[..., None, :]).sum(-1)

    def __call__(self, phi: np.ndarray) -> np.ndarray:
        """Ĉₖ(φ) for k = 0 … order, (..., order + 1); φ in [0, 1]."""
        k = np.arange(self.order + 1)
        if self.rigid:
            return np.zeros(phi.shape + (k.size,))
        if not math.isnan(self.constant):
            return phi[..., None] ** (k + 1) / ((k + 1) * self.constant)
        i = np.clip(np.searchsorted(self.starts, phi, side="right") - 1, 0, self.starts.size - 1)
        start = self.starts[i]
        return self.cumulative[i] + self._piece(start, self.s0[i], self.slope[i], start, phi)


def _profile(stiffness: BeamStiffness, key: str) -> tuple[np.ndarray, np.ndarray]:
    prof = stiffness.profiles.get(key) if isinstance(stiffness, TaperedStiffness) else None
    if prof is None:
        return np.zeros(1), np.array([float(getattr(stiffness, key))])
    return prof


@dataclass(frozen=True, eq=False)
class TaperedStiffness(BeamStiffness):
    """Section stiffnesses varying linearly between stations along the span.

    The uniform attributes (``EI`` …) are what reads one number (the span averages, or
    the values of what no station gives); :attr:`profiles` holds the stations.

    Attributes:
        profiles: per key of ``EI``, ``EI_lateral``, ``EA``, ``GJ`` that stations give,
            their fractions of the span and values, ``(at, values)``; a key absent here
            is uniform at its attribute.
    """

    profiles: dict[str, tuple[np.ndarray, np.ndarray]] = field(default_factory=dict)

    # Two tapered beams are the same only when they are one (their profiles are arrays).
    __eq__ = object.__eq__
    __hash__ = object.__hash__

    def __post_init__(self) -> None:
        super().__post_init__()
        object.__setattr__(
            self,
            "_compliance",
            {
                key: Compliance(*_profile(self, key), order=order)
                for key, order in (("EI", 4), ("EI_lateral", 4), ("EA", 2), ("GJ", 0))
            },
        )

    def compliance(self, key: str) -> Compliance:
        """The moment integrals of ``key``'s compliance."""
        return self._compliance[key]  # type: ignore[attr-defined,no-any-return]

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
        """As :meth:`BeamStiffness.response_batch`, integrated along the stations."""
        return tapered_response_batch(
            self,
            length,
            q_root,
            q_tip,
            forces,
            force_positions,
            moments,
            moment_positions,
            x,
            ramps,
            ramp_positions,
        )


def _uniform_compliance(stiffness: BeamStiffness) -> dict[str, Compliance]:
    return {
        key: Compliance(np.zeros(1), np.array([float(getattr(stiffness, key))]), order)
        for key, order in (("EI", 4), ("EI_lateral", 4), ("EA", 2), ("GJ", 0))
    }


def _bend(
    comp: Compliance,
    L: np.ndarray,
    phi: np.ndarray,
    q0: np.ndarray,
    q1: np.ndarray,
    p: np.ndarray,
    alpha: np.ndarray,
    m: np.ndarray,
    beta: np.ndarray,
    c: np.ndarray,
    rho: np.ndarray,
) -> tuple[np.ndarray, np.ndarray]:
    """Deflection and slope in one bending plane (module docstring), (..., s) each.

    L (..., 1); φ (..., s) sections; q0, q1 (..., 1); point forces p at α (..., k); point
    moments m at β (..., j); ramps c at ρ (..., r); positions as span fractions.
    """
    if comp.rigid:
        return np.zeros_like(phi), np.zeros_like(phi)
    C = comp(phi)  # (..., s, 5)
    ph = phi
    # Linear load: M(Lf) = L² Σ pⱼ fʲ.
    dq = q1 - q0
    poly = [q0 / 2.0 + dq / 3.0, -q0 - dq / 2.0, q0 / 2.0, dq / 6.0]
    v = sum(pj * (ph * C[..., j] - C[..., j + 1]) for j, pj in enumerate(poly)) * L**4
    s = sum(pj * C[..., j] for j, pj in enumerate(poly)) * L**3
    if p.shape[-1]:
        mu = np.minimum(ph[..., :, None], alpha[..., None, :])
        Cm = comp(mu)
        ph3, al = ph[..., :, None], alpha[..., None, :]
        pp = p[..., None, :]
        v = v + (pp * (ph3 * al * Cm[..., 0] - (ph3 + al) * Cm[..., 1] + Cm[..., 2])).sum(-1) * L**3
        s = s + (pp * (al * Cm[..., 0] - Cm[..., 1])).sum(-1) * L**2
    if m.shape[-1]:
        mu = np.minimum(ph[..., :, None], beta[..., None, :])
        Cm = comp(mu)
        mm = m[..., None, :]
        v = v + (mm * (ph[..., :, None] * Cm[..., 0] - Cm[..., 1])).sum(-1) * L**2
        s = s + (mm * Cm[..., 0]).sum(-1) * L
    if c.shape[-1]:
        ph3, r = ph[..., :, None], rho[..., None, :]
        mu = np.minimum(ph3, r)
        Cm = comp(mu)
        Cx = np.broadcast_to(C[..., :, None, :], Cm.shape)
        cc = c[..., None, :]
        # Inboard of ρ: M = c L³ [(1−ρ)³/3 + (ρ − f)(1−ρ)²/2], linear in f.
        a1 = (1.0 - r) ** 2 / 2.0
        a0 = (1.0 - r) ** 3 / 3.0 + r * a1
        v_in = a0 * (ph3 * Cm[..., 0] - Cm[..., 1]) - a1 * (ph3 * Cm[..., 1] - Cm[..., 2])
        s_in = a0 * Cm[..., 0] - a1 * Cm[..., 1]
        # Outboard of ρ: M = c L³ [(1−f)³/3 + (f − ρ)(1−f)²/2], a cubic in f.
        b = [1.0 / 3.0 - r / 2.0, r - 0.5, -r / 2.0, np.full_like(r, 1.0 / 6.0)]
        D = Cx - Cm
        v_out = sum(bj * (ph3 * D[..., j] - D[..., j + 1]) for j, bj in enumerate(b))
        s_out = sum(bj * D[..., j] for j, bj in enumerate(b))
        v = v + (cc * (v_in + v_out)).sum(-1) * L**5
        s = s + (cc * (s_in + s_out)).sum(-1) * L**4
    return v, s


def _stretch(
    comp: Compliance,
    L: np.ndarray,
    phi: np.ndarray,
    q0: np.ndarray,
    q1: np.ndarray,
    p: np.ndarray,
    alpha: np.ndarray,
    c: np.ndarray,
    rho: np.ndarray,
) -> np.ndarray:
    """Axial displacement u(x) = ∫₀ˣ N/EA, (..., s)."""
    if comp.rigid:
        return np.zeros_like(phi)
    C = comp(phi)
    dq = q1 - q0
    # N(Lf) = L [q0 (1 − f) + dq (1 − f²)/2].
    u = ((q0 + dq / 2.0) * C[..., 0] - q0 * C[..., 1] - dq / 2.0 * C[..., 2]) * L**2
    if p.shape[-1]:
        Cm = comp(np.minimum(phi[..., :, None], alpha[..., None, :]))
        u = u + (p[..., None, :] * Cm[..., 0]).sum(-1) * L
    if c.shape[-1]:
        ph3, r = phi[..., :, None], rho[..., None, :]
        Cm = comp(np.minimum(ph3, r))
        D = np.broadcast_to(C[..., :, None, :], Cm.shape) - Cm
        # N = c L² (1−ρ)²/2 inboard of ρ, c L² [(1−ρ)² − (f−ρ)²]/2 outboard.
        a = (1.0 - r) ** 2 / 2.0
        out = (a - r * r / 2.0) * D[..., 0] + r * D[..., 1] - D[..., 2] / 2.0
        u = u + (c[..., None, :] * (a * Cm[..., 0] + out)).sum(-1) * L**3
    return u


def tapered_response_batch(
    stiffness: BeamStiffness,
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
    """Section displacements and rotations, integrated along the stations.

    The call of :func:`boomkit.beam.response_batch`, plus ramp loads ``ramps``
    (..., r, 3) [N/m²] starting at ``ramp_positions`` (..., r) [m]. A plain
    :class:`BeamStiffness` is integrated as a constant (the check of both ways).

    Returns:
        Displacement [m] and rotation vector [rad] of each section, both (..., s, 3).
    """
    comp = (
        stiffness._compliance  # type: ignore[attr-defined]
        if isinstance(stiffness, TaperedStiffness)
        else _uniform_compliance(stiffness)
    )
    L = np.asarray(length, dtype=float)
    if L.ndim and L.shape[-1] != 1:
        L = L[..., None]
    phi = np.clip(x / L, 0.0, 1.0)
    lead = np.shape(q_root)[:-1]
    if ramps is None or ramp_positions is None:
        ramps = np.zeros((*lead, 0, 3))
        ramp_positions = np.zeros((*lead, 0))
    alpha, beta, rho = force_positions / L, moment_positions / L, ramp_positions / L
    f, m, c = forces, moments, ramps
    q0, q1 = q_root[..., None, :], q_tip[..., None, :]
    v, dv = _bend(
        comp["EI"], L, phi, q0[..., 1], q1[..., 1], f[..., 1], alpha, m[..., 2], beta,
        c[..., 1], rho,
    )  # fmt: skip
    w, dw = _bend(
        comp["EI_lateral"], L, phi, q0[..., 2], q1[..., 2], f[..., 2], alpha, -m[..., 1], beta,
        c[..., 2], rho,
    )  # fmt: skip
    u = _stretch(comp["EA"], L, phi, q0[..., 0], q1[..., 0], f[..., 0], alpha, c[..., 0], rho)
    gj = comp["GJ"]
    if gj.rigid or m.shape[-2] == 0:
        twist = np.zeros_like(phi)
    else:
        Cm = gj(np.minimum(phi[..., :, None], beta[..., None, :]))
        twist = (m[..., None, :, 0] * Cm[..., 0]).sum(-1) * L
    return np.stack([u, v, w], axis=-1), np.stack([twist, -dw, dv], axis=-1)


#: The stiffnesses a tapered section model integrates along the stations.
STIFFNESS_KEYS = ("EI", "EI_lateral", "EA", "GJ")


def section_model(spec: BeamSpec) -> BeamStiffness:
    """The section model of a ``<beam>``: uniform, or tapered where stations vary it.

    A :class:`TaperedStiffness` when stations give one of ``EI``, ``EI_lateral``, ``EA``,
    ``GJ`` different values; otherwise the uniform :class:`BeamStiffness` (whose closed
    forms every uniform link keeps), also when only ``A``, ``W`` or ``W_lateral`` vary.
    """
    values = {key: float(getattr(spec, key)) for key in STIFFNESS_KEYS}
    profiles = {}
    for key in STIFFNESS_KEYS:
        prof = spec.profile(key)
        if prof is not None and np.ptp(prof[1]) > 0:
            profiles[key] = (prof[0].copy(), prof[1].copy())
    if not profiles:
        return BeamStiffness(**values)
    return TaperedStiffness(**values, profiles=profiles)
