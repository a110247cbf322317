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

from collections.abc import Callable, Sequence
from dataclasses import dataclass, fields
from typing import TYPE_CHECKING, NamedTuple

import numpy as np

from boomkit.beam import (
    ForcePolynomials,
    OutboardSums,
    SectionForces,
    fold_ramps,
    force_polynomials,
    outboard_sums,
)
from boomkit.link_loads import LinkLoads
from boomkit.model import BeamSpec, FlexLink

if TYPE_CHECKING:
    from boomkit.deflection import Engine
    from boomkit.states import BatchState

__all__ = [
    "CHUNK",
    "PER_INTERVAL",
    "ZOOMS",
    "ZOOM_POINTS",
    "LinkStress",
    "SpanLoads",
    "link_stress",
    "links_stress",
    "span_loads",
    "span_maxima",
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
#: Poses whose stress is worked out together: the samples of more outgrow the CPU's
#: caches (10,000 poses of the 52 m boom: 2.1× faster than all at once).
CHUNK = 128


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

    def part(self, start: int, stop: int) -> SpanLoads:
        """Poses ``start`` to ``stop`` (views)."""
        rows = slice(start, stop)
        return SpanLoads(**{f.name: getattr(self, f.name)[rows] for f in fields(self)})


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


def _compiled_interp() -> Callable[[np.ndarray, np.ndarray, np.ndarray], np.ndarray]:
    """What ``np.interp`` calls for real data, without its per-call checks (same bits).

    numpy's private name, so taken only where it answers as ``np.interp`` does (numpy
    1.x has no ``numpy._core``; a later numpy may change it): ``np.interp`` otherwise.
    """
    try:
        from numpy._core.multiarray import interp
    except ImportError:  # pragma: no cover - numpy 1.x
        return np.interp
    x, xp, fp = np.array([0.25, 1.5]), np.array([0.0, 1.0]), np.array([2.0, 4.0])
    try:
        same = np.array_equal(interp(x, xp, fp), np.interp(x, xp, fp))
    except Exception:  # pragma: no cover - a numpy whose private function differs
        return np.interp
    return interp if same else np.interp


_interp = _compiled_interp()


#: A section property as the stress reads it: absent (``None``), one number, or its
#: stations' fractions and values.
_Property = float | tuple[np.ndarray, np.ndarray] | None


class _Terms(NamedTuple):
    """What the stress of a spec reads, worked out once per spec (:func:`_terms`).

    Attributes:
        stations: the stations' span fractions, sorted and distinct, (s,).
        W: ``W`` (:data:`_Property`).
        W_lateral: ``W_lateral``.
        A: ``A``.
    """

    stations: np.ndarray
    W: _Property
    W_lateral: _Property
    A: _Property


#: The rows of a search that are one link's: its terms and where its rows are.
_Block = tuple[_Terms, slice]


def _terms(spec: BeamSpec) -> _Terms:
    """The spec's :class:`_Terms`, cached on it (every pose of every study reads them)."""
    terms: _Terms | None = spec.__dict__.get("_stress_terms")
    if terms is None:

        def read(key: str) -> _Property:
            if not _given(spec, key):
                return None
            prof = spec.profile(key)
            return float(spec.value_at(key, 0.0)) if prof is None else prof

        stations = np.array(sorted({s.at for s in spec.stations}), dtype=float)
        stations.setflags(write=False)
        terms = _Terms(stations, read("W"), read("W_lateral"), read("A"))
        object.__setattr__(spec, "_stress_terms", terms)  # frozen: a cache, not a field
    return terms


def _value(prop: _Property, fractions: np.ndarray) -> np.ndarray | float:
    """A given property at ``fractions``: one number where it is uniform (no array to fill)."""
    if isinstance(prop, tuple):
        return _interp(fractions, prop[0], prop[1])
    assert prop is not None
    return prop


def _values(blocks: list[_Block], key: str, fractions: np.ndarray) -> np.ndarray | float:
    """Property ``key`` at ``fractions`` (rows first), each block's rows its link's."""
    if len(blocks) == 1:
        return _value(getattr(blocks[0][0], key), fractions)
    out = np.empty_like(fractions)
    for terms, rows in blocks:
        out[rows] = _value(getattr(terms, key), fractions[rows])
    return out


def stress_at(spec: BeamSpec, forces: SectionForces, fractions: np.ndarray) -> np.ndarray:
    """σ = |N|/A + |M|/W + |M_lateral|/W_lateral [Pa] of sections at span ``fractions``.

    A missing ``A`` or ``W_lateral`` drops its term (module docstring).

    Raises:
        ValueError: ``W`` is not given.
    """
    if _terms(spec).W is None:
        raise ValueError("beam property W is not given")
    f = np.asarray(fractions, dtype=float)
    N, M, M_lateral = np.abs(forces.N), np.abs(forces.M), np.abs(forces.M_lateral)
    return _sigma([(_terms(spec), slice(None))], N, M, M_lateral, f)


def _sigma(
    blocks: list[_Block], N: np.ndarray, M: np.ndarray, M_lateral: np.ndarray, fractions: np.ndarray
) -> np.ndarray:
    """The stress formula (:func:`stress_at`), of the three internal forces' magnitudes.

    Every block's terms give the same properties (:func:`span_maxima` groups them so).
    """
    terms = blocks[0][0]
    sigma = M / _values(blocks, "W", fractions)
    if terms.W_lateral is not None:
        sigma += M_lateral / _values(blocks, "W_lateral", fractions)
    if terms.A is not None:
        sigma += N / _values(blocks, "A", fractions)
    return sigma


#: The samples of an interval and of a zoom, as fractions of it.
_SAMPLES = np.linspace(0.0, 1.0, PER_INTERVAL + 1)
_ZOOM = np.linspace(0.0, 1.0, ZOOM_POINTS)
_SAMPLES.setflags(write=False)
_ZOOM.setflags(write=False)


def _coefficients(p: ForcePolynomials, out: np.ndarray | None = None) -> np.ndarray:
    """N, M and M_lateral of intervals in powers of x, (powers, 3, n, intervals, 1).

    N is quadratic; its x³ coefficient is 0, which leaves every Horner step of its
    value unchanged (0·x + c₂ = c₂ exactly; only the sign of a zero may differ, and the
    stress takes magnitudes), so the three go through one Horner's rule. ``out``: where to
    write them, zero-filled.
    """
    c = np.zeros((4, 3, *p.moment.shape[:2], 1)) if out is None else out  # out: zeros
    c[:3, 0, ..., 0] = p.force[..., 0].transpose(2, 0, 1)
    c[:, 1:, ..., 0] = p.moment[..., 2:0:-1].transpose(2, 3, 0, 1)
    return c


def _horner(c: np.ndarray, x: np.ndarray) -> np.ndarray:
    """Σ c_k x^k of polynomials c (powers, ...) at x (broadcasting against c[k])."""
    out = c[-1] * x
    for k in range(c.shape[0] - 2, 0, -1):
        out += c[k]
        out *= x
    out += c[0]
    return out


def span_maximum(spec: BeamSpec, loads: SpanLoads) -> tuple[np.ndarray, np.ndarray]:
    """The largest stress over the span and where, at n poses (module docstring).

    Every pose's arithmetic is its own, so the poses go :data:`CHUNK` at a time (the
    same bits as all at once).

    Args:
        spec: the link's beam properties (``W`` given, see :func:`stressed`).
        loads: its loads (:func:`span_loads`).

    Returns:
        The largest σ [Pa] and its distance from the joint [m], both (n,).
    """
    n = loads.length.shape[0]
    if n <= CHUNK:
        return _span_maximum(spec, loads)
    parts = [_span_maximum(spec, loads.part(i, i + CHUNK)) for i in range(0, n, CHUNK)]
    return np.concatenate([p[0] for p in parts]), np.concatenate([p[1] for p in parts])


def _span_maximum(spec: BeamSpec, loads: SpanLoads) -> tuple[np.ndarray, np.ndarray]:
    """:func:`span_maximum` of poses all at once."""
    terms = _terms(spec)
    part = _intervals(terms, loads)
    c = _coefficients(force_polynomials(loads.length, part.q_root, part.q_tip, part.sums))
    return _search([(terms, slice(None))], part.lo, part.hi, c, loads.length)


def span_maxima(
    specs: Sequence[BeamSpec], loads: Sequence[SpanLoads]
) -> list[tuple[np.ndarray, np.ndarray]]:
    """:func:`span_maximum` of several links, searched together (one pose's links).

    Each link's intervals and polynomials are its own; the search of them is
    elementwise (and so are the polynomials of their loads), so links whose stress has
    the same terms go through it as one, their intervals padded by empty, unloaded ones
    at the tip (zero polynomials: σ = 0 there, which no interval's maximum is below, and a
    tie keeps the first). The same bits as link by link.
    """
    out: list[tuple[np.ndarray, np.ndarray] | None] = [None] * len(specs)
    groups: dict[tuple[bool, bool], list[int]] = {}
    for j, spec in enumerate(specs):
        terms = _terms(spec)
        if loads[j].length.shape[0] > CHUNK:
            out[j] = span_maximum(spec, loads[j])
        else:
            groups.setdefault((terms.W_lateral is None, terms.A is None), []).append(j)
    for chosen in groups.values():
        prepared = [_intervals(_terms(specs[j]), loads[j]) for j in chosen]
        sizes = [part.lo.shape for part in prepared]
        total, widest = sum(n for n, _ in sizes), max(i for _, i in sizes)
        # Every link's intervals in one set of rows, the padding empty and unloaded.
        lo, hi = np.empty((total, widest)), np.empty((total, widest))
        q_root, q_tip = np.zeros((total, widest, 3)), np.zeros((total, widest, 3))
        sums = OutboardSums(*(np.zeros((total, widest, 3)) for _ in range(3)))
        L = np.concatenate([loads[j].length for j in chosen])
        blocks: list[_Block] = []
        start = 0
        for j, part, (n, i) in zip(chosen, prepared, sizes, strict=True):
            rows = slice(start, start + n)
            lo[rows, :i], hi[rows, :i] = part.lo, part.hi
            lo[rows, i:] = hi[rows, i:] = L[rows, None]
            per_section = part.q_root.ndim == 3  # else one line load a span
            q_root[rows, :i] = part.q_root if per_section else part.q_root[:, None]
            q_tip[rows, :i] = part.q_tip if per_section else part.q_tip[:, None]
            for whole, own in zip(sums, part.sums, strict=True):
                whole[rows, :i] = own
            blocks.append((_terms(specs[j]), rows))
            start += n
        c = _coefficients(force_polynomials(L, q_root, q_tip, sums))
        best, where = _search(blocks, lo, hi, c, L)
        for j, (_, rows) in zip(chosen, blocks, strict=True):
            out[j] = best[rows], where[rows]
    return [o for o in out if o is not None]


class _Intervals(NamedTuple):
    """One link's intervals between breakpoints at n poses, and their loads.

    Attributes:
        lo: where each starts [m], (n, intervals).
        hi: where it ends [m], (n, intervals).
        q_root: the line load at the root [N/m], (n, 3), or each interval's (n, intervals,
            3) with the ramps folded in (:func:`~boomkit.beam.fold_ramps`).
        q_tip: at the tip, likewise.
        sums: the point loads outboard of each interval, (n, intervals, 3) each.
    """

    lo: np.ndarray
    hi: np.ndarray
    q_root: np.ndarray
    q_tip: np.ndarray
    sums: OutboardSums


def _intervals(terms: _Terms, loads: SpanLoads) -> _Intervals:
    """A link's :class:`_Intervals`."""
    L = loads.length
    n = L.shape[0]
    Lc = L[:, None]
    cuts = [
        np.zeros((n, 1)),
        Lc * terms.stations,
        loads.force_positions,
        loads.moment_positions,
        loads.ramp_positions,
        Lc,
    ]
    breaks = np.concatenate(cuts, axis=1)
    breaks.sort(axis=1)
    lo, hi = breaks[:, :-1], breaks[:, 1:]
    lo3 = lo[..., None]
    # Which point loads are outboard of the inside of each interval (none lies inside).
    sums = outboard_sums(
        loads.force_positions[:, None, :] > lo3,
        loads.forces,
        loads.force_positions,
        loads.moment_positions[:, None, :] > lo3,
        loads.moments,
    )
    q_root, q_tip = loads.q_root, loads.q_tip
    if loads.ramps is not None and loads.ramp_positions is not None and loads.ramps.shape[1]:
        # No ramp starts inside an interval (their starts are breakpoints).
        q_root, q_tip, sums = fold_ramps(
            L, q_root, q_tip, sums, loads.ramps, loads.ramp_positions, lo
        )
    return _Intervals(lo, hi, q_root, q_tip, sums)


def _search(
    blocks: list[_Block], lo: np.ndarray, hi: np.ndarray, c: np.ndarray, L: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """The largest σ of rows of intervals ``lo``–``hi`` and where (module docstring)."""
    n = L.shape[0]
    x = (hi - lo)[..., None] * _SAMPLES
    x += lo[..., None]  # (n, intervals, samples)
    sigma = _stress(blocks, c, x, L[:, None, None]).reshape(n, -1)
    flat = sigma.argmax(axis=1)
    rows = np.arange(n)
    interval, sample = np.divmod(flat, _SAMPLES.size)
    best = sigma[rows, flat]
    where = x.reshape(n, -1)[rows, flat]
    mine = c[:, :, rows, interval]  # (powers, 3, n, 1): one interval a pose
    a, b = lo[rows, interval], hi[rows, interval]
    a, span, Lz = a[:, None], (b - a)[:, None], L[:, None]
    step: float | np.ndarray = 1.0 / PER_INTERVAL
    centre = _SAMPLES[sample]
    for _ in range(ZOOMS):
        # centre ∈ [0, 1] and step > 0: each end is clipped on one side only.
        low = np.maximum(centre - step, 0.0)
        high = np.minimum(centre + step, 1.0)
        width = high - low
        u = width[:, None] * _ZOOM
        u += low[:, None]
        xz = span * u
        xz += a  # (n, zoom points)
        sz = _stress(blocks, mine, xz, Lz)
        k = sz.argmax(axis=1)
        top = sz[rows, k]
        better = top > best
        best = np.where(better, top, best)
        where = np.where(better, xz[rows, k], where)
        centre = u[rows, k]
        step = width / (ZOOM_POINTS - 1)
    return best, where


def _stress(blocks: list[_Block], c: np.ndarray, x: np.ndarray, L: np.ndarray) -> np.ndarray:
    """σ at sections x of intervals whose polynomials are ``c`` (:func:`_coefficients`).

    Either x is (n, intervals, samples) and L (n, 1, 1), or x (n, samples), c one
    interval a pose and L (n, 1).
    """
    forces = _horner(c, x)
    np.abs(forces, out=forces)
    return _sigma(blocks, forces[0], forces[1], forces[2], x / L)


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
    return links_stress([link], [loads])[0]


def links_stress(links: Sequence[FlexLink], loads: Sequence[LinkLoads]) -> list[LinkStress]:
    """:func:`link_stress` of several links (a pose's), their spans searched together.

    The same bits as link by link (:func:`span_maxima`).
    """
    known = [k for k, link in enumerate(links) if stressed(link.spec)]
    if len(known) == 1:
        k = known[0]
        found = [span_maximum(links[k].spec, span_loads(loads[k]))]
    else:
        found = span_maxima([links[k].spec for k in known], [span_loads(loads[k]) for k in known])
    maxima = dict(zip(known, found, strict=True))
    out = []
    for k, link in enumerate(links):
        n = loads[k].length.shape[0]
        if k not in maxima:
            nan = np.full(n, np.nan)
            out.append(LinkStress(nan, nan, nan))
            continue
        sigma, at = maxima[k]
        f_y = link.spec.f_y
        utilisation = sigma / f_y if f_y is not None else np.full(n, np.nan)
        out.append(LinkStress(sigma, at, utilisation))
    return out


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
