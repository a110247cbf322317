"""Normal stress and utilisation of every flexible link, the largest over its span.

The stress of a section is the largest normal stress of its cross-section from the
axial force and both bending moments, σ = |N|/A + |M|/W + |M_lateral|/W_lateral, the
internal forces from :func:`boomkit.beam.internal_forces` (the loads outboard of the
section) and the section properties from the link's ``<beam>`` or its stations
(piecewise linear). Shear and torsion are left out: in a welded box their stresses are
small where the bending stress is largest (at the corners, τ from shear is zero there),
and combining them needs the section's shape, which the beam model does not carry.

What is missing is dropped in words: without ``W`` a link has no stress (``None`` /
NaN); without ``A`` the axial term |N|/A is dropped, without ``W_lateral`` the lateral
term; without ``f_y`` the stress has no utilisation.

The largest value over the span (:func:`span_maximum`). Between breakpoints — the root,
the tip, every station and every point load or moment — the internal forces are
polynomials (N quadratic, M cubic) and the properties linear, so σ is smooth there
except at zeros of N or M, where it has a convex kink that is never a maximum. Each
interval is sampled at :data:`PER_INTERVAL` + 1 evenly spaced points, its ends included
(so both sides of every point load and moment), and the best sample is refined
:data:`ZOOMS` times by :data:`ZOOM_POINTS` points between its two neighbours. The final
spacing is h = ℓ/32 · (2/15)³ ≈ ℓ/13,500 of the interval length ℓ; at a smooth maximum
σ' = 0, so the value found is below the largest by at most h² max|σ''|/8 (relative
3e-10 for a cubic moment with |σ''| ℓ² ≤ 6 σ). Where two separate peaks of an interval
are within the coarse sampling error of each other the refinement may climb the lower,
which still bounds the error by (ℓ/32)² max|σ''|/8 of the higher. The tests compare the
maximum with 10,000 evenly spaced sections (1e-6 relative).

In second order the loads are the theory's (equilibrium on the bent boom, its
beam-column couples included), so the moments hold the P-δ moment of the outboard loads.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, NamedTuple

import numpy as np

from boomkit.beam import (
    ForcePolynomials,
    SectionForces,
    fold_ramps,
    force_polynomials,
    outboard_sums,
)
from boomkit.model import BeamSpec, FlexLink
from boomkit.statics import LinkLoads

if TYPE_CHECKING:
    from boomkit.deflection import Engine
    from boomkit.states import BatchState

__all__ = [
    "PER_INTERVAL",
    "ZOOMS",
    "ZOOM_POINTS",
    "LinkStress",
    "SpanLoads",
    "link_stress",
    "span_loads",
    "span_maximum",
    "stress_at",
    "stressed",
    "utilisations",
    "utilised",
]

#: Subintervals every interval between breakpoints is first sampled at.
PER_INTERVAL = 32
#: Refinements of the best sample …
ZOOMS = 3
#: … each by this many points between its two neighbours.
ZOOM_POINTS = 16


@dataclass(frozen=True)
class SpanLoads:
    """The loads of one link at n poses, as the stress reads them (beam frame).

    Attributes:
        length: span L [m], (n,).
        q_root: line load at the root [N/m], (n, 3).
        q_tip: at the tip [N/m], (n, 3), linear in between.
        forces: point forces [N], (n, k, 3).
        force_positions: where [m], (n, k).
        moments: point moments [N·m], (n, j, 3).
        moment_positions: where [m], (n, j).
        ramps: ramp loads c·(x − r)₊ [N/m²], (n, r, 3), added to the line load.
        ramp_positions: where they start [m], (n, r).
    """

    length: np.ndarray
    q_root: np.ndarray
    q_tip: np.ndarray
    forces: np.ndarray
    force_positions: np.ndarray
    moments: np.ndarray
    moment_positions: np.ndarray
    ramps: np.ndarray | None = None
    ramp_positions: np.ndarray | None = None

    def __post_init__(self) -> None:
        if self.ramps is None or self.ramp_positions is None:
            n = self.length.shape[0]
            object.__setattr__(self, "ramps", np.zeros((n, 0, 3)))
            object.__setattr__(self, "ramp_positions", np.zeros((n, 0)))


def span_loads(loads: LinkLoads) -> SpanLoads:
    """The one place the stress reads a link's loads (a new load kind is added here)."""
    return SpanLoads(
        length=loads.length,
        q_root=loads.q_root,
        q_tip=loads.q_tip,
        forces=loads.forces,
        force_positions=loads.positions,
        moments=loads.moments,
        moment_positions=loads.positions,
        ramps=loads.ramps,
        ramp_positions=loads.ramp_positions,
    )


def stressed(spec: BeamSpec) -> bool:
    """Whether a link's stress is known: its ``W`` is given (uniformly or by a station)."""
    return spec.W is not None or spec.profile("W") is not None


def utilised(spec: BeamSpec) -> bool:
    """Whether a link's utilisation is known: its ``W`` and ``f_y`` are given."""
    return stressed(spec) and spec.f_y is not None


def _given(spec: BeamSpec, key: str) -> bool:
    return spec.uniform_value(key) is not None or spec.profile(key) is not None


def stress_at(spec: BeamSpec, forces: SectionForces, fractions: np.ndarray) -> np.ndarray:
    """σ = |N|/A + |M|/W + |M_lateral|/W_lateral [Pa] of sections at span ``fractions``.

    A missing ``A`` or ``W_lateral`` drops its term (module docstring).

    Raises:
        ValueError: ``W`` is not given.
    """
    return _sigma(spec, forces.N, forces.M, forces.M_lateral, fractions)


def _property(spec: BeamSpec, key: str, fractions: np.ndarray) -> np.ndarray | float:
    """``key`` at ``fractions``: one number where it is uniform (no array to fill)."""
    if spec.profile(key) is None:
        return float(spec.value_at(key, 0.0))
    return spec.value_at(key, fractions)


def _sigma(
    spec: BeamSpec, N: np.ndarray, M: np.ndarray, M_lateral: np.ndarray, fractions: np.ndarray
) -> np.ndarray:
    """The stress formula (:func:`stress_at`), of the three internal forces."""
    sigma = np.abs(M) / _property(spec, "W", fractions)
    if _given(spec, "W_lateral"):
        sigma += np.abs(M_lateral) / _property(spec, "W_lateral", fractions)
    if _given(spec, "A"):
        sigma += np.abs(N) / _property(spec, "A", fractions)
    return sigma


class _Coefficients(NamedTuple):
    """N, M and M_lateral of intervals in powers of x, (n, intervals, powers) each."""

    N: np.ndarray
    M: np.ndarray
    M_lateral: np.ndarray

    @classmethod
    def of(cls, p: ForcePolynomials) -> _Coefficients:
        return cls(p.force[..., 0], p.moment[..., 2], p.moment[..., 1])

    def pick(self, rows: np.ndarray, columns: np.ndarray) -> _Coefficients:
        """Interval ``columns[i]`` of pose ``rows[i]``, as one interval per pose."""
        return _Coefficients(*(c[rows, columns][:, None] for c in self))


def _horner(c: np.ndarray, x: np.ndarray) -> np.ndarray:
    """Σ c_k x^k of intervals' polynomials c (n, I, P) at their samples x (n, I, S)."""
    out = c[..., -1, None] * x
    for k in range(c.shape[-1] - 2, 0, -1):
        out += c[..., k, None]
        out *= x
    return out + c[..., 0, None]


def span_maximum(spec: BeamSpec, loads: SpanLoads) -> tuple[np.ndarray, np.ndarray]:
    """The largest stress over the span and where, at n poses (module docstring).

    Args:
        spec: the link's beam properties (``W`` given, see :func:`stressed`).
        loads: its loads (:func:`span_loads`).

    Returns:
        The largest σ [Pa] and its distance from the joint [m], both (n,).
    """
    L = loads.length
    n = L.shape[0]
    stations = np.array(sorted({s.at for s in spec.stations}), dtype=float)
    cuts = [
        np.zeros((n, 1)),
        L[:, None] * stations,
        loads.force_positions,
        loads.moment_positions,
        loads.ramp_positions,
        L[:, None],
    ]
    breaks = np.sort(np.concatenate(cuts, axis=1), axis=1)
    lo, hi = breaks[:, :-1], breaks[:, 1:]
    # Which point loads are outboard of the inside of each interval (none lies inside).
    sums = outboard_sums(
        loads.force_positions[:, None, :] > lo[..., None],
        loads.forces,
        loads.force_positions,
        loads.moment_positions[:, None, :] > lo[..., None],
        loads.moments,
    )
    q_root, q_tip = loads.q_root, loads.q_tip
    if loads.ramps is not None and loads.ramp_positions is not None and loads.ramps.shape[1]:
        # No ramp starts inside an interval (their starts are breakpoints).
        q_root, q_tip, sums = fold_ramps(
            L, q_root, q_tip, sums, loads.ramps, loads.ramp_positions, lo
        )
    coefficients = _Coefficients.of(force_polynomials(L, q_root, q_tip, sums))
    t = np.linspace(0.0, 1.0, PER_INTERVAL + 1)
    x = lo[..., None] + (hi - lo)[..., None] * t  # (n, intervals, samples)
    sigma = _stress(spec, coefficients, x, L)
    flat = sigma.reshape(n, -1).argmax(axis=1)
    rows = np.arange(n)
    interval, sample = np.divmod(flat, t.size)
    best = sigma.reshape(n, -1)[rows, flat]
    where = x.reshape(n, -1)[rows, flat]
    mine = coefficients.pick(rows, interval)
    a, b = lo[rows, interval], hi[rows, interval]
    step: float | np.ndarray = 1.0 / PER_INTERVAL
    centre = t[sample]
    for _ in range(ZOOMS):
        low = np.clip(centre - step, 0.0, 1.0)
        high = np.clip(centre + step, 0.0, 1.0)
        u = low[:, None] + (high - low)[:, None] * np.linspace(0.0, 1.0, ZOOM_POINTS)
        xz = (a + (b - a) * u.T).T[:, None, :]
        sz = _stress(spec, mine, xz, L)[:, 0]
        k = sz.argmax(axis=1)
        better = sz[rows, k] > best
        best = np.where(better, sz[rows, k], best)
        where = np.where(better, xz[rows, 0, k], where)
        centre = u[rows, k]
        step = (high - low) / (ZOOM_POINTS - 1)
    return best, where


def _stress(spec: BeamSpec, c: _Coefficients, x: np.ndarray, L: np.ndarray) -> np.ndarray:
    """σ at sections x (n, intervals, samples) of intervals whose polynomials are ``c``."""
    fractions = x / L[:, None, None]
    return _sigma(spec, _horner(c.N, x), _horner(c.M, x), _horner(c.M_lateral, x), fractions)


@dataclass(frozen=True)
class LinkStress:
    """The largest stress of one link at n poses.

    Attributes:
        max_stress: the largest σ over the span [Pa], (n,); NaN without ``W``.
        max_stress_at: where, from the joint [m], (n,); NaN without ``W``.
        utilisation: max_stress / f_y, (n,); NaN without ``W`` or ``f_y``.
    """

    max_stress: np.ndarray
    max_stress_at: np.ndarray
    utilisation: np.ndarray


def link_stress(link: FlexLink, loads: LinkLoads) -> LinkStress:
    """The largest stress of a link over its span, and its utilisation, at n poses."""
    spec = link.spec
    n = loads.length.shape[0]
    if not stressed(spec):
        nan = np.full(n, np.nan)
        return LinkStress(nan, nan, nan)
    sigma, at = span_maximum(spec, span_loads(loads))
    f_y = spec.f_y
    utilisation = sigma / f_y if f_y is not None else np.full(n, np.nan)
    return LinkStress(sigma, at, utilisation)


def utilisations(
    engine: Engine, state: BatchState, links: Sequence[int] | None = None
) -> np.ndarray:
    """The utilisation of links of an engine at the poses of a state, (n, links).

    NaN for a link without ``W`` or ``f_y``. The batch path of studies, sweeps and the
    worst-case search: computed only when asked, so an evaluation of the engine does
    not pay for it.

    Args:
        engine: the engine that evaluated the state.
        state: its results (their loads are the theory's).
        links: the links' indices, every link when ``None``.
    """
    chosen = range(len(engine.tables)) if links is None else links
    out = [link_stress(engine.tables[k].link, state.loads[k]).utilisation for k in chosen]
    return np.stack(out, axis=1) if out else np.zeros((state.q.shape[0], 0))
