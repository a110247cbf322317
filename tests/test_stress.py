"""The largest stress over a span (boomkit.stress) against dense evaluation and closed forms."""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest
from stressed_boom import F_Y, stressed_urdf

import boomkit
from boomkit.beam import internal_forces
from boomkit.model import BeamSpec, Station
from boomkit.stress import (
    CHUNK,
    SpanLoads,
    link_stress,
    span_maxima,
    span_maximum,
    stress_at,
    utilisations,
)

L = 6.0  # [m]


def _spec(**kw: object) -> BeamSpec:
    base: dict[str, object] = {"EI": 1e8, "EI_lateral": 5e7, "A": 0.02, "W": 2e-3}
    base["W_lateral"] = 1.5e-3
    base.update(kw)
    return BeamSpec(**base)  # type: ignore[arg-type]


TAPERED = _spec(
    stations=(
        Station(0.0, (("W", 4e-3), ("A", 0.03), ("W_lateral", 3e-3))),
        Station(0.45, (("W", 1.5e-3),)),
        Station(1.0, (("W", 0.8e-3), ("A", 0.012), ("W_lateral", 0.6e-3))),
    )
)


def _random_loads(rng: np.random.Generator, n: int, k: int = 5) -> SpanLoads:
    positions = rng.uniform(0, L, (n, k))
    positions[:, 0] = L  # a tip load, as a child joint gives
    return SpanLoads(
        length=np.full(n, L),
        q_root=rng.normal(0, 3e3, (n, 3)),
        q_tip=rng.normal(0, 3e3, (n, 3)),
        forces=rng.normal(0, 2e4, (n, k, 3)),
        force_positions=positions,
        moments=rng.normal(0, 3e4, (n, k, 3)),
        moment_positions=positions,
    )


def _dense(spec: BeamSpec, loads: SpanLoads, count: int = 10_000) -> np.ndarray:
    """σ at ``count`` evenly spaced sections, the stations and the point loads, both sides.

    (The stress jumps at a point load and has a kink at a station of a tapered W: evenly
    spaced sections alone miss them by the slope times the spacing.)
    """
    n = loads.length.shape[0]
    stations = np.array([s.at * L for s in spec.stations])
    x = np.concatenate(
        [
            np.broadcast_to(np.linspace(0.0, L, count), (n, count)),
            np.broadcast_to(stations, (n, stations.size)),
            loads.force_positions,
            loads.moment_positions,
        ],
        axis=1,
    )
    out = []
    for inclusive in (True, False):
        f = internal_forces(
            loads.length,
            loads.q_root,
            loads.q_tip,
            loads.forces,
            loads.force_positions,
            loads.moments,
            loads.moment_positions,
            x,
            inclusive,
        )
        out.append(stress_at(spec, f, x / L))
    return np.concatenate(out, axis=1)


@pytest.mark.parametrize("spec", [_spec(), TAPERED], ids=["uniform", "tapered"])
def test_span_maximum_matches_ten_thousand_sections(spec: BeamSpec):
    """Within 1e-6 of a brute-force 10,000-section evaluation, never below it by more."""
    rng = np.random.default_rng(19)
    loads = _random_loads(rng, 40)
    best, at = span_maximum(spec, loads)
    brute = _dense(spec, loads).max(axis=1)
    assert np.all(best >= brute * (1 - 1e-6))
    np.testing.assert_allclose(best, brute, rtol=1e-6)
    # The maximum is a value of the stress, at the place given (one side or the other).
    for i in range(5):
        one = SpanLoads(*(np.asarray(a)[i : i + 1] for a in loads.__dict__.values()))
        sides = []
        for inclusive in (True, False):
            f = internal_forces(
                one.length, one.q_root, one.q_tip, one.forces, one.force_positions,
                one.moments, one.moment_positions, np.array([[at[i]]]), inclusive,
            )  # fmt: skip
            sides.append(float(stress_at(spec, f, np.array([[at[i] / L]]))[0, 0]))
        assert max(sides) == pytest.approx(best[i], rel=1e-12)


def test_an_interior_maximum_is_found_to_the_closed_form():
    """Uniform load down, tip force up: |M| = |P(L − x) − q(L − x)²/2| peaks at L − x = P/q."""
    q, p = 4e3, 1.5e4
    loads = SpanLoads(
        length=np.array([L]),
        q_root=np.array([[0.0, -q, 0.0]]),
        q_tip=np.array([[0.0, -q, 0.0]]),
        forces=np.array([[[0.0, p, 0.0]]]),
        force_positions=np.array([[L]]),
        moments=np.zeros((1, 1, 3)),
        moment_positions=np.array([[L]]),
    )
    spec = _spec(A=None, W_lateral=None)
    best, at = span_maximum(spec, loads)
    peak = p * p / (2 * q)
    assert best[0] == pytest.approx(peak / spec.W, rel=1e-12)
    assert at[0] == pytest.approx(L - p / q, abs=1e-6)


def test_uniform_cantilever_stress_is_largest_at_the_root():
    """A load q along y and a tip pull N: σ = N/A + qL²/(2W) + 0, at x = 0."""
    q, n = 2e3, 5e4
    loads = SpanLoads(
        length=np.array([L]),
        q_root=np.array([[0.0, q, 0.0]]),
        q_tip=np.array([[0.0, q, 0.0]]),
        forces=np.array([[[n, 0.0, 0.0]]]),
        force_positions=np.array([[L]]),
        moments=np.zeros((1, 1, 3)),
        moment_positions=np.array([[L]]),
    )
    spec = _spec()
    best, at = span_maximum(spec, loads)
    assert best[0] == pytest.approx(n / spec.A + q * L * L / 2 / spec.W, rel=1e-12)
    assert at[0] == 0.0


def test_missing_moduli_drop_their_term_or_the_stress():
    """No W: no stress; no W_lateral or A: that term is left out; no f_y: no utilisation."""
    rng = np.random.default_rng(5)
    loads = _random_loads(rng, 6)
    x = np.broadcast_to(np.linspace(0, L, 7), (6, 7))
    f = internal_forces(
        loads.length, loads.q_root, loads.q_tip, loads.forces, loads.force_positions,
        loads.moments, loads.moment_positions, x,
    )  # fmt: skip
    full = stress_at(_spec(), f, x / L)
    bending = stress_at(_spec(A=None, W_lateral=None), f, x / L)
    np.testing.assert_allclose(bending, np.abs(f.M) / 2e-3, rtol=1e-13)
    np.testing.assert_allclose(
        full, bending + np.abs(f.M_lateral) / 1.5e-3 + np.abs(f.N) / 0.02, rtol=1e-13
    )
    with pytest.raises(ValueError, match="W is not given"):
        stress_at(_spec(W=None), f, x / L)


def test_batch_utilisation_is_the_poses_own(tmp_path: Path):
    """The batch path gives, pose by pose, what pose_state gives."""
    boom = boomkit.load(stressed_urdf(tmp_path))
    engine = boom.engine()
    rng = np.random.default_rng(2)
    q = rng.uniform(boom.lower, boom.upper, (16, 4))
    state = engine.evaluate(q)
    u = utilisations(engine, state)
    assert u.shape == (16, 3)
    for i in (0, 7, 15):
        one = boom.pose(q[i])
        np.testing.assert_allclose(u[i], [x.utilisation for x in one.links], rtol=1e-12)
    ls = link_stress(engine.tables[0].link, state.loads[0])
    np.testing.assert_allclose(ls.utilisation, ls.max_stress / F_Y, rtol=1e-14)


@pytest.mark.parametrize("spec", [_spec(), TAPERED], ids=["uniform", "tapered"])
def test_poses_beyond_a_chunk_are_each_their_own(spec: BeamSpec):
    """More poses than one chunk: every pose's maximum to the bit what it is alone."""
    rng = np.random.default_rng(8)
    n = 2 * CHUNK + 5
    loads = _random_loads(rng, n)
    sigma, at = span_maximum(spec, loads)
    assert sigma.shape == at.shape == (n,)
    for i in (0, CHUNK - 1, CHUNK, 2 * CHUNK + 4):
        one_sigma, one_at = span_maximum(spec, loads.part(i, i + 1))
        assert one_sigma[0] == sigma[i] and one_at[0] == at[i]
    head_sigma, head_at = span_maximum(spec, loads.part(0, CHUNK))
    assert np.array_equal(head_sigma, sigma[:CHUNK]) and np.array_equal(head_at, at[:CHUNK])


def test_links_searched_together_are_each_their_own():
    """span_maxima of links of other terms, intervals and point loads: each link's own bits."""
    rng = np.random.default_rng(10)
    specs = [TAPERED, _spec(), _spec(A=None, W_lateral=None), _spec(W_lateral=None), TAPERED]
    loads = [_random_loads(rng, 1, k) for k in (5, 1, 3, 2, 8)]
    ramped = _random_loads(rng, 1, 2)
    loads[4] = SpanLoads(
        **{f: getattr(ramped, f) for f in ("length", "q_root", "q_tip", "forces")},
        force_positions=ramped.force_positions,
        moments=ramped.moments,
        moment_positions=ramped.moment_positions,
        ramps=rng.normal(0, 2e3, (1, 3, 3)),
        ramp_positions=np.array([[0.5, 2.0, 4.5]]),
    )
    together = span_maxima(specs, loads)
    assert len(together) == len(specs)
    for spec, load, (sigma, at) in zip(specs, loads, together, strict=True):
        alone = span_maximum(spec, load)
        assert sigma[0] == alone[0][0] and at[0] == alone[1][0]
    assert span_maxima([], []) == []


def test_the_section_properties_are_read_once_per_spec():
    """The stress caches what it reads of a spec on it; a pickled copy works it out again."""
    import pickle

    spec = replace(TAPERED)
    rng = np.random.default_rng(9)
    loads = _random_loads(rng, 3)
    first = span_maximum(spec, loads)
    cached = spec.__dict__["_stress_terms"]
    assert cached.stations.tolist() == [0.0, 0.45, 1.0]
    assert cached.W is spec.profile("W") and cached.A is spec.profile("A")
    again = span_maximum(spec, loads)
    assert spec.__dict__["_stress_terms"] is cached
    assert np.array_equal(first[0], again[0]) and np.array_equal(first[1], again[1])
    copy = pickle.loads(pickle.dumps(spec))
    assert copy == spec and "_stress_terms" not in copy.__dict__
    assert np.array_equal(span_maximum(copy, loads)[0], first[0])
    uniform = _spec(A=None)
    span_maximum(uniform, loads)
    terms = uniform.__dict__["_stress_terms"]
    assert (terms.W, terms.W_lateral, terms.A) == (2e-3, 1.5e-3, None)


#: Extended, raised and folded poses of the 24 m boom [deg], light and heavy.
FE_POSES = [(0, 5, -5, 35), (0, 53, -5, 35), (0, 53, -73, -49), (0, 37, -5, 35)]
FE_LOADS = [
    boomkit.Load(density=7000),
    boomkit.Load(density=19646, wind_pressure=250),
    boomkit.Load(density=7000, wind_pressure=250, wind_direction=(0.6, 0.8, 0.0)),
]


@pytest.mark.parametrize("q_deg", FE_POSES)
@pytest.mark.parametrize("load", FE_LOADS, ids=["still", "heavy-wind", "oblique-wind"])
def test_max_stress_matches_the_opensees_frame(tmp_path: Path, q_deg, load):
    """Within 0.2 % of the linear FE in linear theory and of the corotational FE in second order.

    The FE's stress is |N|/A + |M|/W + |M_lat|/W_lat at its element ends (16 elements a
    link, the point loads at nodes), its moments the corotational frame's own in second
    order: the P-δ moment of the outboard loads, which linear theory misses (the
    corotational FE's stresses differ from linear theory's by several per cent here).
    """
    fe_opensees = pytest.importorskip(
        "fe_opensees", reason="OpenSeesPy needs Debian's libblas3 and liblapack3"
    )
    boom = boomkit.load(stressed_urdf(tmp_path))
    q = np.radians(q_deg)
    for theory, corotational in (("linear", False), ("second-order", True)):
        state = boom.pose(q, load=load, theory=theory)
        fe = fe_opensees.opensees_max_stress(boom, q, load, 16, corotational=corotational)
        for link in state.links:
            sigma, at = fe[link.name]
            assert link.max_stress == pytest.approx(sigma, rel=2e-3), (theory, link.name)
            assert link.max_stress_at == pytest.approx(at, abs=0.02 * link.length)


def test_second_order_stress_holds_the_p_delta_moment(tmp_path: Path):
    """The heavy raised boom: linear theory's stress misses the corotational FE's by > 1 %."""
    fe_opensees = pytest.importorskip(
        "fe_opensees", reason="OpenSeesPy needs Debian's libblas3 and liblapack3"
    )
    boom = boomkit.load(stressed_urdf(tmp_path))
    q, load = np.radians((0, 37, -5, 35)), boomkit.Load(density=19646)
    fe = fe_opensees.opensees_max_stress(boom, q, load, 16, corotational=True)
    linear = boom.pose(q, load=load).links
    second = boom.pose(q, load=load, theory="second-order").links
    miss = [abs(x.max_stress / fe[x.name][0] - 1) for x in linear]
    assert max(miss) > 1e-2
    assert all(abs(x.max_stress / fe[x.name][0] - 1) < 2e-3 for x in second)
    assert all(s.max_stress > x.max_stress for s, x in zip(second, linear, strict=True))


#: (theory, FE, tolerance of the luffing and of the lateral moment as fractions of the
#: link's largest, and the FE's noise out of the luffing plane [N·m], [N]). The FE stands
#: in for GJ = inf with a huge torsional stiffness: its end forces, from the
#: displacements, carry rounding noise of about 1 N·m out of the luffing plane (its
#: torsion, which should be 0, reads 1.4 N·m). In second order the theory lumps the
#: beam-column moment as couples at 8 Gauss nodes, so between them the internal moment
#: is a staircase of the smooth P-δ moment (exact at the root): 4e-4 of the largest
#: luffing and 1.8e-3 of the largest lateral moment measured here.
ALONG = [("linear", False, (1e-9, 1e-9), 2.0), ("second-order", True, (1e-3, 2.5e-3), 2.0)]


@pytest.mark.parametrize(("theory", "corotational", "tol", "noise"), ALONG)
def test_internal_forces_along_the_span_match_the_fe_element_ends(
    tmp_path: Path, theory, corotational, tol, noise
):
    """M, M_lateral and N at every element end of the FE, not only the largest (ALONG)."""
    fe_opensees = pytest.importorskip(
        "fe_opensees", reason="OpenSeesPy needs Debian's libblas3 and liblapack3"
    )
    boom = boomkit.load(stressed_urdf(tmp_path))
    q, load = np.radians((0, 37, -5, 35)), boomkit.Load(density=19646, wind_pressure=250)
    ends = fe_opensees.opensees_solve(boom, q, load, 16, corotational=corotational).ends
    engine = boom.engine(load, theory=theory)
    state = engine.evaluate(q[None])
    for t, ld in zip(engine.tables, state.loads, strict=True):
        x = np.array([[a for a, _, _ in ends[t.link.name]]])
        fe = np.abs(np.array([f[:6] for _, _, f in ends[t.link.name]]))
        f = internal_forces(
            ld.length, ld.q_root, ld.q_tip, ld.forces, ld.positions, ld.moments, ld.positions,
            x, inclusive=False,
        )  # fmt: skip
        # In second order the corotational FE's N is along each element's deflected chord,
        # boomkit's along the link's: they differ by the chord's slope times the shear (up
        # to 2 % of N here, 0.1 % at the root, whose chord is already turned; 2e-4 of the
        # stress), so only the moments are compared there.
        pairs = [(f.M[0], fe[:, 5], tol[0], 0.0), (f.M_lateral[0], fe[:, 4], tol[1], noise)]
        if theory == "linear":
            pairs.append((f.N[0], fe[:, 0], tol[1], noise))
        for got, want, rel, floor in pairs:
            np.testing.assert_allclose(np.abs(got), want, atol=rel * want.max() + floor, rtol=0)


def test_the_span_maximum_follows_the_own_weight_of_a_tapered_area():
    """Ramp loads (own weight following A(x)) enter the stress: brute force over the span agrees."""
    from boomkit.beam import internal_forces
    from boomkit.model import BeamSpec, Station
    from boomkit.stress import SpanLoads, span_maximum, stress_at

    L = 9.0
    spec = BeamSpec(
        EI=1e8,
        EI_lateral=5e7,
        A=0.02,
        W=0.01,
        W_lateral=0.006,
        stations=(
            Station(0.0, (("W", 0.014), ("A", 0.03))),
            Station(0.4, (("W", 0.010), ("A", 0.02))),
            Station(1.0, (("W", 0.004), ("A", 0.012))),
        ),
    )
    loads = SpanLoads(
        length=np.array([L]),
        q_root=np.array([[-300.0, -2.5e3, 200.0]]),
        q_tip=np.array([[-100.0, -900.0, 200.0]]),
        forces=np.array([[[-2e3, -6e3, 1e3]]]),
        force_positions=np.array([[L]]),
        moments=np.zeros((1, 1, 3)),
        moment_positions=np.array([[L]]),
        ramps=np.array([[[-30.0, -900.0, 0.0], [20.0, 700.0, 0.0]]]),
        ramp_positions=np.array([[0.4 * L, 0.7 * L]]),
    )
    got, at = span_maximum(spec, loads)
    x = np.linspace(0.0, L, 20001)[None]
    forces = internal_forces(
        loads.length,
        loads.q_root,
        loads.q_tip,
        loads.forces,
        loads.force_positions,
        loads.moments,
        loads.moment_positions,
        x,
        ramps=loads.ramps,
        ramp_positions=loads.ramp_positions,
    )
    brute = stress_at(spec, forces, x / L)[0]
    assert got[0] == pytest.approx(brute.max(), rel=1e-6)
    assert at[0] == pytest.approx(x[0, brute.argmax()], abs=L / 10000)
    without = SpanLoads(
        **{**loads.__dict__, "ramps": np.zeros((1, 0, 3)), "ramp_positions": np.zeros((1, 0))}
    )
    assert abs(span_maximum(spec, without)[0][0] - got[0]) > 1e-3 * got[0]  # the ramps matter
