"""Section models: the tapered cantilever against closed forms and direct integration."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.integrate import quad

import boomkit
from boomkit.beam import BeamStiffness, CantileverLoad, response, response_batch, root_reaction
from boomkit.sections import Compliance, TaperedStiffness, section_model, tapered_response_batch

EI0, L = 2.0e8, 9.0
NONE3, NONE = np.zeros((0, 3)), np.zeros(0)


def _linear_taper(c: float) -> TaperedStiffness:
    """EI(x) = EI0 (1 − c x/L), the other stiffnesses uniform."""
    ends = (np.array([0.0, 1.0]), np.array([EI0, EI0 * (1.0 - c)]))
    return TaperedStiffness(
        EI=EI0 * (1 - c / 2), EI_lateral=EI0, EA=3e9, GJ=1e8, profiles={"EI": ends}
    )


def _log_integral(c: float, power: int) -> float:
    """∫₀¹ (1 − t)^power / (1 − c t) dt in closed form (u = 1 − c t, d = c − 1)."""
    d = c - 1.0
    u1, u0 = 1.0, 1.0 - c
    if power == 2:
        prim = lambda u: u * u / 2 + 2 * d * u + d * d * np.log(u)  # noqa: E731
    else:
        prim = lambda u: u**3 / 3 + 1.5 * d * u * u + 3 * d * d * u + d**3 * np.log(u)  # noqa: E731
    return (prim(u1) - prim(u0)) / c ** (power + 1)


@pytest.mark.parametrize("c", [0.1, 0.5, 0.8])
def test_linearly_tapered_cantilever_under_a_tip_force_is_the_log_closed_form(c):
    """v(L) = P L³/EI0 ∫(1−t)²/(1−ct), v′(L) = P L²/EI0 [1/c − (1 − 1/c) ln(1 − c)/c]."""
    P = 1.0e4
    st = _linear_taper(c)
    r = response(st, CantileverLoad(L, forces=[[0, P, 0]], force_positions=[L]), L)
    v = P * L**3 / EI0 * _log_integral(c, 2)
    slope = P * L**2 / EI0 * (1 / c - (1 - 1 / c) * np.log(1 - c) / c)
    assert r.displacement[0, 1] == pytest.approx(v, rel=1e-9)
    assert r.rotation[0, 2] == pytest.approx(slope, rel=1e-9)


@pytest.mark.parametrize("c", [0.1, 0.5, 0.8])
def test_linearly_tapered_cantilever_under_a_uniform_load_is_the_log_closed_form(c):
    """M = q L²(1−t)²/2: v(L) = q L⁴/(2 EI0) ∫(1−t)³/(1−ct), v′(L) = q L³/(2 EI0) ∫(1−t)²/(1−ct)."""
    q = 3.0e3
    st = _linear_taper(c)
    r = response(st, CantileverLoad(L, q_root=[0, q, 0], q_tip=[0, q, 0]), L)
    assert r.displacement[0, 1] == pytest.approx(
        q * L**4 / (2 * EI0) * _log_integral(c, 3), rel=1e-9
    )
    assert r.rotation[0, 2] == pytest.approx(q * L**3 / (2 * EI0) * _log_integral(c, 2), rel=1e-9)


STATIONS = {
    "EI": (np.array([0.0, 0.3, 0.7, 1.0]), np.array([4e8, 2.5e8, 1.2e8, 0.6e8])),
    "EI_lateral": (np.array([0.2, 0.9]), np.array([2e8, 0.5e8])),
    "EA": (np.array([0.0, 1.0]), np.array([8e9, 3e9])),
    "GJ": (np.array([0.1, 0.5, 1.0]), np.array([9e7, 6e7, 2e7])),
}


def _reference(load: CantileverLoad, x: float) -> np.ndarray:
    """u, v, w, twist, v′, w′ at x by direct integration of the section forces (scipy quad)."""
    at = [*load.force_positions, *load.moment_positions, *load.ramp_positions]
    knots = sorted({0.0, x, *(f * L for key in STATIONS for f in STATIONS[key][0]), *at})
    knots = [k for k in knots if k <= x]

    def stiff(key: str, xi: float) -> float:
        return float(np.interp(xi / L, *STATIONS[key]))

    def q(s: float) -> np.ndarray:
        out = load.q_root + (load.q_tip - load.q_root) * s / L
        return out + (load.ramps * np.maximum(s - load.ramp_positions, 0.0)[:, None]).sum(0)

    def moment(xi: float, axis: int) -> float:
        """Bending moment at ξ of the outboard loads (M_z for axis 1, −M_y for axis 2)."""
        m = quad(lambda s: q(s)[axis] * (s - xi), xi, L, points=at or None, limit=200)[0]
        for f, a in zip(load.forces, load.force_positions, strict=True):
            m += f[axis] * (a - xi) if a > xi else 0.0
        for mm, b in zip(load.moments, load.moment_positions, strict=True):
            m += (mm[2] if axis == 1 else -mm[1]) if b > xi else 0.0
        return m

    def axial(xi: float) -> float:
        n = quad(lambda s: q(s)[0], xi, L, points=at or None, limit=200)[0]
        return n + sum(
            f[0] for f, a in zip(load.forces, load.force_positions, strict=True) if a > xi
        )

    def torque(xi: float) -> float:
        return sum(m[0] for m, b in zip(load.moments, load.moment_positions, strict=True) if b > xi)

    def integral(fn) -> float:
        return sum(
            quad(fn, a, b, epsabs=0, epsrel=1e-12, limit=200)[0]
            for a, b in zip(knots, knots[1:], strict=False)
        )

    out = [integral(lambda xi: axial(xi) / stiff("EA", xi))]
    for axis, key in ((1, "EI"), (2, "EI_lateral")):
        out.append(integral(lambda xi, a=axis, k=key: (x - xi) * moment(xi, a) / stiff(k, xi)))
    out.append(integral(lambda xi: torque(xi) / stiff("GJ", xi)))
    for axis, key in ((1, "EI"), (2, "EI_lateral")):
        out.append(integral(lambda xi, a=axis, k=key: moment(xi, a) / stiff(k, xi)))
    return np.array(out)


def test_piecewise_tapered_cantilever_matches_direct_integration_under_every_load_kind():
    """Linear and ramp loads, point forces and moments in all axes, at sections across the span."""
    st = TaperedStiffness(EI=1.0, EI_lateral=1.0, EA=1.0, GJ=1.0, profiles=STATIONS)
    load = CantileverLoad(
        L,
        q_root=[300.0, -2e3, 800.0],
        q_tip=[-100.0, -500.0, 1200.0],
        forces=[[1e3, -4e3, 2e3], [-2e3, 1e3, 5e2]],
        force_positions=[3.1, L],
        moments=[[2e3, -1e3, 3e3], [-5e2, 4e2, -2e3]],
        moment_positions=[5.4, 8.0],
        ramps=[[40.0, -300.0, 150.0], [-20.0, 200.0, -50.0]],
        ramp_positions=[2.0, 6.5],
    )
    for x in (1.3, 4.7, L):
        r = response(st, load, x)
        got = np.array([*r.displacement[0], r.rotation[0, 0], r.rotation[0, 2], -r.rotation[0, 1]])
        want = _reference(load, x)
        scale = np.abs(want).max()
        assert np.allclose(got, want, rtol=1e-6, atol=1e-9 * scale), (x, got, want)


def test_tapered_integration_of_a_constant_section_is_the_uniform_closed_form():
    """The two section models check each other: every load kind, a batch of random cases."""
    rng = np.random.default_rng(7)
    st = BeamStiffness(EI=2e8, EI_lateral=5e7, EA=3e9, GJ=4e7)
    n = 6
    q0, q1 = rng.normal(size=(n, 3)) * 1e3, rng.normal(size=(n, 3)) * 1e3
    f, a = rng.normal(size=(n, 4, 3)) * 1e4, rng.uniform(0, L, (n, 4))
    m = rng.normal(size=(n, 4, 3)) * 1e4
    x = np.sort(rng.uniform(0, L, (n, 7)), axis=1)
    d0, r0 = response_batch(st, L, q0, q1, f, a, m, a, x)
    d1, r1 = tapered_response_batch(st, L, q0, q1, f, a, m, a, x)
    assert np.abs(d1 - d0).max() < 1e-12 * np.abs(d0).max()
    assert np.abs(r1 - r0).max() < 1e-12 * np.abs(r0).max()
    # A ramp from the root is a linear load rising from zero: c L at the tip.
    c = rng.normal(size=(n, 1, 3)) * 1e2
    zero = np.zeros((n, 3))
    d2, r2 = st.response_batch(
        L, zero, zero, f[:, :0], a[:, :0], m[:, :0], a[:, :0], x, c, zero[:, :1]
    )
    d3, r3 = response_batch(st, L, zero, c[:, 0] * L, f[:, :0], a[:, :0], m[:, :0], a[:, :0], x)
    assert np.abs(d2 - d3).max() < 1e-12 * np.abs(d3).max()
    assert np.abs(r2 - r3).max() < 1e-12 * np.abs(r3).max()


def test_quadrature_of_a_nearly_constant_stiffness_is_the_polynomial_integral():
    """The Gauss pieces of Ĉₖ(φ) = ∫₀^φ fᵏ/S reproduce φ^(k+1)/((k+1) S) for S constant."""
    comp = Compliance(np.array([0.0, 0.4, 1.0]), np.array([5.0, 5.0, 5.0 * (1 + 1e-14)]), order=4)
    assert np.isnan(comp.constant)
    phi = np.linspace(0.0, 1.0, 13)
    k = np.arange(5)
    exact = phi[:, None] ** (k + 1) / ((k + 1) * 5.0)
    assert np.abs(comp(phi) - exact).max() < 1e-13


def test_steep_taper_is_split_into_pieces_of_bounded_ratio():
    """EI falling 50-fold over one segment still integrates to 1e-12 of the closed form."""
    c = 0.98
    st = _linear_taper(c)
    r = response(st, CantileverLoad(L, forces=[[0, 1.0, 0]], force_positions=[L]), L)
    assert r.displacement[0, 1] == pytest.approx(L**3 / EI0 * _log_integral(c, 2), rel=1e-12)


def _area_urdf(write_urdf, com: float, beam: str) -> boomkit.Boom:
    """A 4 m, 500 kg arm whose centre of mass is at ``com``, its <beam> holding ``beam``."""
    from conftest import _cantilever_urdf

    return boomkit.load(write_urdf(_cantilever_urdf('EI="1e7"', 500, 4.0, com, beam)))


AREA = '<station at="0" A="0.04"/><station at="0.25" A="0.035"/><station at="0.8" A="0.01"/>'


def _area(f: np.ndarray) -> np.ndarray:
    return np.interp(f, [0.0, 0.25, 0.8], [0.04, 0.035, 0.01])


def _area_centre() -> float:
    mean = quad(_area, 0, 1, points=[0.25, 0.8])[0]
    return quad(lambda f: f * _area(f), 0, 1, points=[0.25, 0.8])[0] / mean


@pytest.mark.parametrize("share", [1.0, 0.6])
def test_own_weight_follows_the_area_and_keeps_the_urdf_mass_and_centre(write_urdf, share):
    """Root reaction = weight, root moment = weight × COM; the sag is the A(x)-weighted one.

    The URDF's centre at the area's centre (share 1) spreads the weight as A(x); nearer
    mid-span, a uniform share (a line mass) mixes in to keep the URDF's centre.
    """
    span, c_a = 4.0, _area_centre()
    centre = share * c_a + (1 - share) / 2
    boom = _area_urdf(write_urdf, centre * span, AREA)
    engine = boom.engine(boomkit.Load())
    q = np.zeros((1, boom.model.nv))
    batch = engine.evaluate(q)
    load = batch.loads[0].at(0)
    assert load.ramps.shape == (2, 3)  # the corners at 0.25 and 0.8 of the span
    force, moment = root_reaction(load)
    g = np.linalg.norm(engine.case.gravity)
    weight = 500 * g
    assert np.linalg.norm(force) == pytest.approx(weight, rel=1e-12)
    assert abs(moment[2]) == pytest.approx(weight * centre * span, rel=1e-12)
    # Tip sag against the integral of the distributed load itself.
    mean = quad(_area, 0, 1, points=[0.25, 0.8])[0]

    def per_length(s: float) -> float:
        return weight / span * (share * _area(s / span) / mean + 1 - share)

    def m(xi: float) -> float:
        return quad(lambda s: per_length(s) * (s - xi), xi, span, points=[1.0, 3.2])[0]

    sag = quad(lambda xi: (span - xi) * m(xi) / 1e7, 0, span, points=[1.0, 3.2], epsrel=1e-12)[0]
    assert abs(batch.tip_displacement[0, 0, 1]) == pytest.approx(sag, rel=1e-9)


def test_section_model_is_uniform_unless_stations_vary_a_stiffness(write_urdf):
    """Only A varying keeps the closed forms (its ramps integrate as a constant section)."""
    boom = _area_urdf(write_urdf, 1.6, AREA)
    assert type(section_model(boom.flex_links[0].spec)) is BeamStiffness
    boom = _area_urdf(write_urdf, 2.0, '<station at="0" EI="2e7"/><station at="1" EI="1e7"/>')
    st = section_model(boom.flex_links[0].spec)
    assert isinstance(st, TaperedStiffness) and set(st.profiles) == {"EI", "EI_lateral"}


def _reach_urdf(write_urdf, name: str, joint: str, span: float) -> boomkit.Boom:
    """A horizontal tapered arm whose span ends at a prismatic or a fixed joint at ``span``."""
    limit = '<limit lower="0" upper="5" effort="1" velocity="1"/><axis xyz="1 0 0"/>'
    body = f"""
  <link name="base"/>
  <joint name="j" type="revolute">
    <parent link="base"/><child link="arm"/>
    <origin xyz="0 0 0"/><axis xyz="0 -1 0"/>
    <limit lower="-1.5" upper="1.5" effort="1" velocity="1"/>
  </joint>
  <link name="arm">
    <inertial><origin xyz="1.7 0 0"/><mass value="120"/>
      <inertia ixx="1" ixy="0" ixz="0" iyy="1" iyz="0" izz="1"/></inertial>
    <beam><station at="0" EI="3e7" EA="4e9" A="0.02"/><station at="0.6" EI="1.5e7" A="0.012"/>
      <station at="1" EI="1e7" EA="2e9" A="0.01"/></beam>
  </link>
  <joint name="ext" type="{joint}">
    <parent link="arm"/><child link="tele"/><origin xyz="{span!r} 0 0"/>
    {limit if joint == "prismatic" else ""}
  </joint>
  <link name="tele">
    <inertial><origin xyz="0 0 0"/><mass value="80"/>
      <inertia ixx="1" ixy="0" ixz="0" iyy="1" iyz="0" izz="1"/></inertial>
  </link>
"""
    return boomkit.load(write_urdf(body, name))


def test_stations_of_a_telescopic_span_are_fractions_of_its_current_span(write_urdf):
    """Extended by d, the arm bends as a fixed arm of span 3 + d with the same stations.

    Its stiffnesses and its own weight (following A(x), its corner at 0.6 of the span a
    ramp load) move with the span: the telescopic link's loads are assembled per pose,
    the fixed one's through its tabulated map and influence matrix.
    """
    tele = _reach_urdf(write_urdf, "t.urdf", "prismatic", 3.0)
    assert tele.flex_links[0].telescopic is not None
    q = np.array([[0.0, 0.0], [0.0, 1.5], [0.3, 2.5]])
    batch = tele.engine(boomkit.Load()).evaluate(q)
    got = batch.tip_displacement[:, 0]
    assert np.allclose(batch.loads[0].ramp_positions[:, 0], 0.6 * (3.0 + q[:, 1]))
    for qk, tip in zip(q, got, strict=True):
        fixed = _reach_urdf(write_urdf, "f.urdf", "fixed", float(3.0 + qk[1]))
        want = fixed.engine(boomkit.Load()).evaluate(qk[:1][None]).tip_displacement[0, 0]
        assert np.allclose(tip, want, rtol=1e-12, atol=1e-15 * np.abs(want).max())
        assert abs(want[1]) > 1e-4  # it bends


def test_outboard_resultants_of_every_load_kind_match_direct_integration():
    """The outboard force and moment at sections: x = 0 is the root reaction, others by quad."""
    from boomkit.beam import internal_forces
    from boomkit.statics import LinkLoads, outboard

    ld = LinkLoads(
        length=np.array([L]),
        q_root=np.array([[300.0, -2e3, 800.0]]),
        q_tip=np.array([[-100.0, -500.0, 1200.0]]),
        forces=np.array([[[1e3, -4e3, 2e3], [-2e3, 1e3, 5e2]]]),
        moments=np.array([[[2e3, -1e3, 3e3], [-5e2, 4e2, -2e3]]]),
        positions=np.array([[3.1, L]]),
        ramps=np.array([[[40.0, -300.0, 150.0], [-20.0, 200.0, -50.0]]]),
        ramp_positions=np.array([[2.0, 6.5]]),
    )
    x = np.array([[0.0, 1.3, 4.7, 7.0]])
    inner = internal_forces(
        ld.length,
        ld.q_root,
        ld.q_tip,
        ld.forces,
        ld.positions,
        ld.moments,
        ld.positions,
        x,
        inclusive=False,
        ramps=ld.ramps,
        ramp_positions=ld.ramp_positions,
    )
    force, moment = outboard(ld, x)[0], inner.moment[0]
    assert np.allclose(inner.force[0], force, rtol=1e-12)
    reaction_f, reaction_m = root_reaction(ld.at(0))
    assert np.allclose(force[0], -reaction_f, rtol=1e-12)
    assert np.allclose(moment[0], -reaction_m, rtol=1e-12)
    load = ld.at(0)

    def q(s: float) -> np.ndarray:
        out = load.q_root + (load.q_tip - load.q_root) * s / L
        return out + (load.ramps * np.maximum(s - load.ramp_positions, 0.0)[:, None]).sum(0)

    for i, xi in enumerate(x[0]):
        pts = [2.0, 3.1, 6.5]
        f = [quad(lambda s, k=k: q(s)[k], xi, L, points=pts)[0] for k in range(3)]
        lever = [
            quad(lambda s, k=k, xi=xi: (s - xi) * q(s)[k], xi, L, points=pts)[0] for k in range(3)
        ]
        m = np.cross([1.0, 0, 0], lever)
        for fk, a, mk in zip(load.forces, load.force_positions, load.moments, strict=True):
            if a > xi:
                f = f + fk
                m = m + np.cross([a - xi, 0, 0], fk) + mk
        assert np.allclose(force[i], f, rtol=1e-10), i
        assert np.allclose(moment[i], m, rtol=1e-10), i
