"""The beam-column effect of second order, integrated exactly along the span.

A load outboard of the section at x acts at a point the bending has moved by u(ξ) − u(x)
from where first order puts it, which adds the bending moment

    ΔM(x) = ∫ₓᴸ u′(ξ) × V(ξ) dξ = ∫ₓᴸ (u(ξ) − u(x)) × q(ξ) dξ + Σₐ₍ₐ>ₓ₎ (u(a) − u(x)) × Fₐ,

V(ξ) the resultant of the loads beyond ξ (the distributed load q and the point forces Fₐ),
u = (0, v, w) the deflection (by which a compressed link bends more, a stretched one
less). The slope u′ is the polynomial of degree 7 through its values at the 8 Gauss
nodes of the span (its error there is that of the interpolation, under 1e-8 of the slope
for the sine of a column near buckling), the distributed resultant a quadratic, so ΔM is
a piecewise polynomial in x — a polynomial outboard of the last point force and one
per gap between them — and its response (rotation ∫₀ˣ ΔM/EI, deflection ∫₀ˣ of that) is
integrated in closed form: no quadrature error, no kink at the nodes (as point couples
lumped at them had: 1 % at 0.7 of a column's Euler load).

For a uniform section (one ``EI``, ``EI_lateral``, ``GJ`` along the span)
under a linear distributed load the response is in closed form (:func:`basis`). A tapered
section (:class:`~boomkit.sections.TaperedStiffness`) or ramp loads (an own weight
following a tapered area: q += c (ξ − r)₊, which adds c L³ [(1 − ρ)² − (max(t, ρ) − ρ)²]/2
to V, a quadratic breaking at ρ = r/L) take :func:`tapered_basis`: ΔM is still exact (a
polynomial of degree ≤ 10 between the point loads and ramp starts), and its response
∫₀ᶠ ΔM/K and ∫₀ᶠ (f − t) ΔM/K is integrated by 12-point Gauss–Legendre on the pieces
between those breaks, the sections and the compliance pieces of
:class:`~boomkit.sections.Compliance` (each stiffness changing by at most 1.5 over a
piece): a polynomial of degree ≤ 11 times an analytic compliance, integrated to rounding.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from boomkit import _second_order
from boomkit.beam import BeamStiffness
from boomkit.kernels import checked
from boomkit.kinematics import cross3
from boomkit.sections import TaperedStiffness

checked("_second_order")  # built, and from this source

__all__ = [
    "GAUSS_F",
    "GAUSS_W",
    "TaperedBasis",
    "basis",
    "kernel_map",
    "beam_column_moment",
    "beam_column_response",
    "moment_basis",
    "slope_polynomial",
    "tapered_basis",
]

#: Gauss–Legendre nodes and weights on [0, 1]: where second order samples each span.
_NODES, _WEIGHTS = np.polynomial.legendre.leggauss(8)
GAUSS_F, GAUSS_W = (_NODES + 1.0) / 2.0, _WEIGHTS / 2.0
#: Node values → coefficients in powers of the span fraction of the degree-7 polynomial.
GAUSS_FIT = np.linalg.inv(np.vander(GAUSS_F, GAUSS_F.size, increasing=True))
_P = np.arange(GAUSS_F.size, dtype=float)  # powers of the slope polynomial


def slope_polynomial(node_rot: np.ndarray) -> np.ndarray:
    """The slope u′ = (0, v′, w′) as a polynomial in the span fraction, (n, 8, 3).

    Args:
        node_rot: the section rotation vectors at the Gauss nodes, beam frame [rad],
            (n, 8, 3) (v′ is the z part, w′ minus the y part).

    Returns:
        Coefficient c_p of f^p, p = 0 … 7, of each component.
    """
    slope = np.zeros(node_rot.shape)
    slope[..., 1] = node_rot[..., 2]
    slope[..., 2] = -node_rot[..., 1]
    return GAUSS_FIT @ slope


def basis(f: np.ndarray, alpha: np.ndarray) -> np.ndarray:
    """The linear map of the beam-column response of sections at ``f`` and loads at ``alpha``.

    The response is bilinear in the slope polynomial (coefficients c_p) and the loads
    (the distributed resultant's quadratic coefficients d_j, the point forces F_k): for
    each load term m (d_0, d_1, d_2, then F_0 …) the map takes the slope's coefficients
    to the vectors whose cross product with that term, summed, is the first integral I1
    and then the second I2 at every section (:func:`beam_column_response`).

    Args:
        f: the sections' span fractions, (…, s).
        alpha: the point loads' span fractions, (…, k).

    Returns:
        Rows (term, integral, section), columns the powers p: (…, (3 + k) × 2 s, 8).
    """
    fr = f[..., None, :, None]  # (…, 1, s, 1)
    r = _P + np.arange(3.0)[:, None, None]  # the power p + j of t in the couple density
    # Of c_p × d_j t^(p+j): I1 = ∫₀ᶠ∫ₜ¹ τ^r dτ dt, I2 its integral, (…, 3, s, 8).
    first = (fr - fr ** (r + 2.0) / (r + 2.0)) / (r + 1.0)
    second = (fr * fr / 2.0 - fr ** (r + 3.0) / ((r + 2.0) * (r + 3.0))) / (r + 1.0)
    distributed = np.concatenate([first, second], axis=-2)  # (…, 3, 2 s, 8)
    # Of c_p × F at α: I1 = ∫₀^g (u(α) − u(t)) dt = g u(α) − U1(g), g = min(f, α), and
    # I2 = g² u(α)/2 − U2(g) + (f − g) I1, per unit L (u = L Σ c_p t^(p+1)/(p+1)).
    g = np.minimum(alpha[..., :, None], f[..., None, :])[..., None]  # (…, k, s, 1)
    at_load = (alpha[..., :, None] ** (_P + 1.0) / (_P + 1.0))[..., None, :]  # (…, k, 1, 8)
    gp = g ** (_P + 2.0)
    lever1 = g * at_load - gp / ((_P + 1.0) * (_P + 2.0))
    lever2 = g * g / 2.0 * at_load - gp * g / ((_P + 1.0) * (_P + 2.0) * (_P + 3.0))
    lever2 = lever2 + (f[..., None, :, None] - g) * lever1
    point = np.concatenate([lever1, lever2], axis=-2)  # (…, k, 2 s, 8)
    out = np.concatenate([distributed, point], axis=-3)
    return out.reshape(*out.shape[:-3], -1, _P.size)


#: The quadrature of the tapered response: Gauss–Legendre points per piece, on [0, 1].
_QUAD_T, _QUAD_W = np.polynomial.legendre.leggauss(12)
_QUAD_T, _QUAD_W = (_QUAD_T + 1.0) / 2.0, _QUAD_W / 2.0
#: The stiffnesses of the twist, the lateral and the luffing bending, in that order.
_KEYS = ("GJ", "EI_lateral", "EI")


@dataclass(frozen=True)
class TaperedBasis:
    """The linear map of the beam-column response with the compliance inside.

    Attributes:
        maps: per stiffness of :data:`_KEYS` (GJ, EI_lateral, EI) the map of
            :func:`basis`, but of ∫₀ᶠ ΔM/K and ∫₀ᶠ (f − t) ΔM/K [1/(N·m²)], with ramp
            terms after the point forces: (3, rows, 8) for all poses or (n, 3, rows, 8).
    """

    maps: np.ndarray


def moment_basis(t: np.ndarray, alpha: np.ndarray, rho: np.ndarray) -> np.ndarray:
    """ΔM at the span fractions ``t`` per load term and power of the slope, (…, m, J, 8).

    ΔM(t) = Σₘ (Σₚ φₘₚ(t) cₚ) × wₘ, the terms wₘ those of :func:`beam_column_response`:
    L² dⱼ of the distributed resultant (φ = (1 − t^(p+j+1))/(p+j+1)), L F of a point
    force at α (φ = (α^(p+1) − min(t, α)^(p+1))/(p+1)) and L³ c of a ramp at ρ
    (φ = ∫ₜ¹ τᵖ [(1 − ρ)² − (max(τ, ρ) − ρ)²]/2 dτ).

    Args:
        t: span fractions, (…, J).
        alpha: the point forces' fractions, (…, k).
        rho: the ramps' starts, (…, r).
    """
    tt = t[..., None, :, None]  # (…, 1, J, 1)
    r = _P + np.arange(3.0)[:, None, None]  # (3, 1, 8)
    distributed = (1.0 - tt ** (r + 1.0)) / (r + 1.0)  # (…, 3, J, 8)
    a = alpha[..., :, None, None]  # (…, k, 1, 1)
    point = (a ** (_P + 1.0) - np.minimum(tt, a) ** (_P + 1.0)) / (_P + 1.0)
    c = rho[..., :, None, None]  # (…, r, 1, 1)
    g = np.maximum(tt, c)

    def antiderivative(x: np.ndarray) -> np.ndarray:
        # ∫ τᵖ (τ − ρ)² dτ.
        return (
            x ** (_P + 3.0) / (_P + 3.0)
            - 2.0 * c * x ** (_P + 2.0) / (_P + 2.0)
            + c * c * x ** (_P + 1.0) / (_P + 1.0)
        )

    ramp = (1.0 - c) ** 2 / 2.0 * (1.0 - tt ** (_P + 1.0)) / (_P + 1.0)
    ramp = ramp - (antiderivative(np.ones_like(g)) - antiderivative(g)) / 2.0
    lead = np.broadcast_shapes(t.shape[:-1], alpha.shape[:-1], rho.shape[:-1])
    parts = [np.broadcast_to(x, (*lead, *x.shape[-3:])) for x in (distributed, point, ramp)]
    return np.concatenate(parts, axis=-3)


def _compliance(stiffness: BeamStiffness, key: str, t: np.ndarray) -> np.ndarray:
    """1/K at the span fractions ``t`` (zero for a rigid K) [1/(N·m²)], like ``t``."""
    prof = stiffness.profiles.get(key) if isinstance(stiffness, TaperedStiffness) else None
    if prof is None:
        return np.full(t.shape, 1.0 / float(getattr(stiffness, key)))
    return 1.0 / np.interp(t, prof[0], prof[1])


def tapered_basis(
    stiffness: BeamStiffness, f: np.ndarray, alpha: np.ndarray, rho: np.ndarray
) -> TaperedBasis:
    """The map of the beam-column response of a tapered link, or under ramps (module docstring).

    Args:
        stiffness: the section model (tapered or uniform).
        f: the sections' span fractions, (…, s).
        alpha: the point forces' fractions, (…, k).
        rho: the ramps' starts, (…, r).
    """
    lead = np.broadcast_shapes(f.shape[:-1], alpha.shape[:-1], rho.shape[:-1])
    cuts = [np.zeros((*lead, 1)), np.ones((*lead, 1))]
    cuts += [np.broadcast_to(np.clip(x, 0.0, 1.0), (*lead, x.shape[-1])) for x in (f, alpha, rho)]
    if isinstance(stiffness, TaperedStiffness):
        for key in _KEYS:
            starts = stiffness.compliance(key).starts if key in stiffness.profiles else None
            if starts is not None:
                cuts.append(np.broadcast_to(starts, (*lead, starts.size)))
    breaks = np.sort(np.concatenate(cuts, axis=-1), axis=-1)
    lo, hi = breaks[..., :-1], breaks[..., 1:]
    t = (lo[..., None] + (hi - lo)[..., None] * _QUAD_T).reshape(*lead, -1)  # (…, J)
    w = ((hi - lo)[..., None] * _QUAD_W).reshape(*lead, -1)
    mid = np.repeat((lo + hi) / 2.0, _QUAD_T.size, axis=-1)
    fs = np.broadcast_to(f, (*lead, f.shape[-1]))[..., :, None]  # (…, s, 1)
    # Each section integrates the pieces inboard of it (its fraction is a break).
    inside = np.where(mid[..., None, :] < fs, w[..., None, :], 0.0)  # (…, s, J)
    phi = moment_basis(t, alpha, rho)  # (…, m, J, 8)
    maps = []
    for key in _KEYS:
        g1 = inside * _compliance(stiffness, key, t)[..., None, :]
        g2 = g1 * (fs - t[..., None, :])
        both = np.concatenate([g1, g2], axis=-2)  # (…, 2 s, J)
        out = np.einsum("...sj,...mjp->...msp", both, phi)
        maps.append(out.reshape(*out.shape[:-3], -1, _P.size))
    return TaperedBasis(np.stack(maps, axis=-3))


def beam_column_response(
    stiffness: BeamStiffness,
    L: np.ndarray,
    coef: np.ndarray,
    q_root: np.ndarray,
    q_tip: np.ndarray,
    forces: np.ndarray,
    where: np.ndarray | TaperedBasis,
    ramps: np.ndarray | None = None,
) -> tuple[np.ndarray, np.ndarray]:
    """The response of a cantilever to the moment ΔM(x) of the module docstring.

    I1(f) = ∫₀ᶠ ΔM dt and I2(f) = ∫₀ᶠ I1 dt (t the span fraction) are, as vectors, the sum
    over the load terms w_m of a_m × w_m, a_m the map ``where`` applied to the slope's
    coefficients: the distributed resultant V(t) = L (d0 + d1 t + d2 t²) gives the terms
    L² (q0 + Δq/2), −L² q0, −L² Δq/2; a point force F the term L F; a ramp c the term
    L³ c. The slope has no axial part, so a × w = (a_y w_z − a_z w_y, a_z w_x, −a_y w_x):
    the bending takes the axial force only, the twist the lateral ones. The rotation is
    L I1/K per component (twist with GJ, the lateral and luffing bending with EI_lateral
    and EI; a rigid one none), the deflection v = L² I2/EI, w = −L² I2/EI_lateral; with a
    :class:`TaperedBasis` the compliance is inside the maps (GJ, EI_lateral, EI in turn).
    One call of the compiled kernel (``boomkit/_second_order.c``, ``bend``), which the
    theory also calls with first order's response and the shortening fused in.

    Args:
        stiffness: the section stiffnesses (uniform).
        L: the span [m], (n,).
        coef: the slope polynomial (:func:`slope_polynomial`), (n, 8, 3).
        q_root: distributed load at the root, beam frame [N/m], (n, 3).
        q_tip: at the tip [N/m], (n, 3); linear in between.
        forces: point forces [N], (n, k, 3).
        where: the map of the sections and the point forces' places (:func:`basis`),
            one for all poses or one per pose; for a tapered link or one under ramps,
            :func:`tapered_basis` (the ramps' places too).
        ramps: ramp loads [N/m²], (n, r, 3), with a :class:`TaperedBasis` only.

    Returns:
        Displacement [m] and rotation vector [rad] of each section, (n, s, 3) each, to be
        added to first order's.
    """
    n, k = coef.shape[0], forces.shape[1]
    maps, stiff = kernel_map(stiffness, where)
    if ramps is None:
        ramps = np.zeros((n, 0, 3))
    s = maps.shape[-2] // (2 * (3 + k + ramps.shape[1]))
    disp, rot = np.empty((n, s, 3)), np.empty((n, s, 3))
    zero = np.zeros((n, s, 3))
    _second_order.bend(
        np.asarray(coef, dtype=float), None, np.asarray(L, dtype=float),
        q_root, q_tip, forces, k, ramps, maps, stiff, GAUSS_FIT, zero, zero,
        np.zeros((n, s)), _NONE, _EMPTY, _EMPTY, disp, rot,
    )  # fmt: skip
    return disp, rot


def kernel_map(
    stiffness: BeamStiffness, where: np.ndarray | TaperedBasis
) -> tuple[np.ndarray, np.ndarray]:
    """The map and stiffnesses as the ``bend`` kernel takes them.

    A :func:`basis` map gets an axis of one map, and the section's GJ, EI_lateral, EI;
    a :class:`TaperedBasis` its three maps as they are, and stiffnesses of one (the
    compliance is inside).
    """
    if isinstance(where, TaperedBasis):
        return where.maps, _ONES
    maps = where[None] if where.ndim == 2 else where[:, None]
    stiff = np.array([stiffness.GJ, stiffness.EI_lateral, stiffness.EI], dtype=float)
    return maps, stiff


_NONE = np.zeros(0, dtype=np.int64)
_EMPTY = np.zeros(0)
_ONES = np.ones(3)


def beam_column_moment(
    L: np.ndarray,
    coef: np.ndarray,
    q_root: np.ndarray,
    q_tip: np.ndarray,
    forces: np.ndarray,
    positions: np.ndarray,
    x: np.ndarray,
    ramps: np.ndarray | None = None,
    ramp_positions: np.ndarray | None = None,
) -> np.ndarray:
    """The beam-column moment ΔM(x) itself (module docstring), beam frame [N·m], (n, s, 3).

    What second order adds to first order's bending moment at the sections ``x`` [m],
    (n, s), from the same slope polynomial and loads as :func:`beam_column_response`
    (point forces [N] (n, k, 3) at ``positions`` [m] (n, k), ramps [N/m²] (n, r, 3)
    starting at ``ramp_positions`` [m] (n, r)).
    """
    f = x / L[:, None]
    dq = q_tip - q_root
    d = np.stack([q_root + dq / 2.0, -q_root, -dq / 2.0], axis=1)  # (n, 3, 3)
    r = _P + np.arange(3.0)[:, None]  # (3, 8)
    # L² Σ c_p × d_j (1 − f^(r+1))/(r+1), r = p + j.
    weights = (1.0 - f[..., None, None] ** (r + 1.0)) / (r + 1.0)  # (n, s, 3, 8)
    products = cross3(coef[:, None], d[:, :, None])  # (n, 3, 8, 3)
    out = (L * L)[:, None, None] * np.einsum("nsjp,njpi->nsi", weights, products)
    if forces.shape[1]:
        # (u(α) − u(min(f, α))) × F, u(t) = L Σ c_p t^(p+1)/(p+1).
        alpha = positions / L[:, None]
        g = np.minimum(f[..., None], alpha[:, None])  # (n, s, k)
        u_a = np.einsum("nkp,npi->nki", alpha[..., None] ** (_P + 1.0) / (_P + 1.0), coef)
        u_g = np.einsum("nskp,npi->nski", g[..., None] ** (_P + 1.0) / (_P + 1.0), coef)
        out = out + L[:, None, None] * cross3(u_a[:, None] - u_g, forces[:, None]).sum(axis=2)
    if ramps is not None and ramp_positions is not None and ramps.shape[1]:
        phi = moment_basis(f, np.zeros((f.shape[0], 0)), ramp_positions / L[:, None])[:, 3:]
        a = np.einsum("nrsp,npi->nrsi", phi, coef)
        out = out + (L**3)[:, None, None] * cross3(a, ramps[:, :, None]).sum(axis=1)
    return out
