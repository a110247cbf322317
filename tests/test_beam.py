"""Cantilever closed forms of boomkit.beam against textbook cases and numerical integration."""

from __future__ import annotations

import numpy as np
import pytest

from boomkit.beam import (
    BeamStiffness,
    CantileverLoad,
    internal_forces,
    response,
    root_reaction,
    tip_response,
)
from boomkit.errors import LoadError

L = 3.0  # [m]
EI = 2.0e6  # [N·m²]
STIFF = BeamStiffness(EI=EI, EI_lateral=EI / 2.0, EA=1.0e8, GJ=4.0e5)


def _v(load: CantileverLoad, x: object = L) -> np.ndarray:
    return response(STIFF, load, x)


def test_uniform_load_tip_is_qL4_over_8EI():
    """A uniform load q gives tip deflection qL⁴/8EI and slope qL³/6EI."""
    q = 1200.0
    r = _v(CantileverLoad(L, q_root=[0, q, 0], q_tip=[0, q, 0]))
    assert r.displacement[0, 1] == pytest.approx(q * L**4 / (8 * EI), rel=1e-12)
    assert r.rotation[0, 2] == pytest.approx(q * L**3 / (6 * EI), rel=1e-12)


def test_tip_force_gives_PL3_over_3EI():
    """A tip force P gives PL³/3EI and slope PL²/2EI."""
    p = 5000.0
    r = _v(CantileverLoad(L, forces=[[0, p, 0]], force_positions=[L]))
    assert r.displacement[0, 1] == pytest.approx(p * L**3 / (3 * EI), rel=1e-12)
    assert r.rotation[0, 2] == pytest.approx(p * L**2 / (2 * EI), rel=1e-12)


def test_tip_moment_gives_ML2_over_2EI():
    """A tip moment M about z gives ML²/2EI and slope ML/EI."""
    m = 800.0
    r = _v(CantileverLoad(L, moments=[[0, 0, m]], moment_positions=[L]))
    assert r.displacement[0, 1] == pytest.approx(m * L**2 / (2 * EI), rel=1e-12)
    assert r.rotation[0, 2] == pytest.approx(m * L / EI, rel=1e-12)


def test_combined_load_is_the_sum_of_the_cases():
    """Uniform load, tip force and tip moment together superpose."""
    q, p, m = -900.0, 2000.0, -300.0
    r = _v(
        CantileverLoad(
            L,
            q_root=[0, q, 0],
            q_tip=[0, q, 0],
            forces=[[0, p, 0]],
            force_positions=[L],
            moments=[[0, 0, m]],
            moment_positions=[L],
        )
    )
    expected = q * L**4 / (8 * EI) + p * L**3 / (3 * EI) + m * L**2 / (2 * EI)
    assert r.displacement[0, 1] == pytest.approx(expected, rel=1e-12)


def test_triangular_load_rising_to_tip_gives_11qL4_over_120EI():
    """A load rising linearly from 0 to q at the tip gives 11qL⁴/120EI."""
    q = 1000.0
    r = _v(CantileverLoad(L, q_tip=[0, q, 0]))
    assert r.displacement[0, 1] == pytest.approx(11 * q * L**4 / (120 * EI), rel=1e-12)
    assert r.rotation[0, 2] == pytest.approx(q * L**3 / (8 * EI), rel=1e-12)


def test_triangular_load_falling_to_tip_gives_qL4_over_30EI():
    """A load falling linearly from q at the root to 0 gives qL⁴/30EI and slope qL³/24EI."""
    q = 1000.0
    r = _v(CantileverLoad(L, q_root=[0, q, 0]))
    assert r.displacement[0, 1] == pytest.approx(q * L**4 / (30 * EI), rel=1e-12)
    assert r.rotation[0, 2] == pytest.approx(q * L**3 / (24 * EI), rel=1e-12)


def test_point_force_inside_span_follows_textbook_curve():
    """A force P at a < L deflects the tip by Pa²(3L − a)/6EI."""
    p, a = 700.0, 1.1
    r = _v(CantileverLoad(L, forces=[[0, p, 0]], force_positions=[a]))
    assert r.displacement[0, 1] == pytest.approx(p * a * a * (3 * L - a) / (6 * EI), rel=1e-12)


def test_curve_matches_double_integration_of_bending_moment():
    """Deflection and slope along the span equal ∫∫M/EI of the same loads, computed numerically."""
    rng = np.random.default_rng(7)
    q0, q1 = rng.uniform(-2000, 2000, 2)
    a = rng.uniform(0, L, 3)
    p = rng.uniform(-3000, 3000, 3)
    b = rng.uniform(0, L, 2)
    m = rng.uniform(-500, 500, 2)
    load = CantileverLoad(
        L,
        q_root=[0, q0, 0],
        q_tip=[0, q1, 0],
        forces=np.column_stack([np.zeros(3), p, np.zeros(3)]),
        force_positions=a,
        moments=np.column_stack([np.zeros(2), np.zeros(2), m]),
        moment_positions=b,
    )
    x = np.linspace(0.0, L, 20001)
    s = np.linspace(0.0, L, 20001)
    qs = q0 + (q1 - q0) * s / L
    moment = np.empty_like(x)
    for k, xk in enumerate(x):
        mask = s >= xk
        moment[k] = np.trapezoid((s[mask] - xk) * qs[mask], s[mask]) if mask.sum() > 1 else 0.0
    moment += (p[None, :] * np.clip(a[None, :] - x[:, None], 0, None)).sum(1)
    moment += (m[None, :] * (b[None, :] > x[:, None])).sum(1)
    dx = x[1] - x[0]
    slope = np.concatenate([[0.0], np.cumsum((moment[1:] + moment[:-1]) / 2) * dx]) / EI
    defl = np.concatenate([[0.0], np.cumsum((slope[1:] + slope[:-1]) / 2) * dx])
    r = _v(load, x[::500])
    scale = np.abs(defl).max()
    np.testing.assert_allclose(r.displacement[:, 1], defl[::500], atol=2e-6 * scale)
    np.testing.assert_allclose(r.rotation[:, 2], slope[::500], atol=2e-6 * np.abs(slope).max())


def test_lateral_plane_uses_EI_lateral_and_sign_of_rotation():
    """A z load bends with EI_lateral and turns the section about −y."""
    p = 1000.0
    r = _v(CantileverLoad(L, forces=[[0, 0, p]], force_positions=[L]))
    assert r.displacement[0, 2] == pytest.approx(p * L**3 / (3 * STIFF.EI_lateral), rel=1e-12)
    assert r.rotation[0, 1] == pytest.approx(-p * L**2 / (2 * STIFF.EI_lateral), rel=1e-12)
    # A moment about +y turns the tip towards −z.
    r = _v(CantileverLoad(L, moments=[[0, 100.0, 0]], moment_positions=[L]))
    assert r.displacement[0, 2] == pytest.approx(-100.0 * L**2 / (2 * STIFF.EI_lateral))
    assert r.rotation[0, 1] == pytest.approx(100.0 * L / STIFF.EI_lateral)


def test_axial_and_torsion_closed_forms():
    """Axial tip force stretches PL/EA, uniform axial load qL²/2EA, tip torque twists TL/GJ."""
    u, rot = tip_response(
        STIFF,
        CantileverLoad(
            L,
            forces=[[5e4, 0, 0]],
            force_positions=[L],
            moments=[[300, 0, 0]],
            moment_positions=[L],
        ),
    )
    assert u[0] == pytest.approx(5e4 * L / STIFF.EA, rel=1e-12)
    assert rot[0] == pytest.approx(300 * L / STIFF.GJ, rel=1e-12)
    u, _ = tip_response(STIFF, CantileverLoad(L, q_root=[-2e3, 0, 0], q_tip=[-2e3, 0, 0]))
    assert u[0] == pytest.approx(-2e3 * L * L / (2 * STIFF.EA), rel=1e-12)


def test_rigid_directions_do_not_move():
    """Infinite stiffnesses give zero response in their direction."""
    stiff = BeamStiffness(EI=float("inf"), EI_lateral=1e6)
    u, rot = tip_response(stiff, CantileverLoad(L, q_root=[1e3, 1e3, 0], q_tip=[1e3, 1e3, 0]))
    assert u[0] == 0.0 and u[1] == 0.0 and rot[2] == 0.0


def test_root_reaction_balances_every_load():
    """The clamp reaction equals minus the resultant force and moment of the loads."""
    load = CantileverLoad(
        L,
        q_root=[0, 100, -50],
        q_tip=[10, 300, 20],
        forces=[[1, 2, 3]],
        force_positions=[2.0],
        moments=[[4, 5, 6]],
        moment_positions=[1.0],
    )
    force, moment = root_reaction(load)
    s = np.linspace(0, L, 200001)
    q = load.q_root[None, :] + (load.q_tip - load.q_root)[None, :] * s[:, None] / L
    f_num = np.trapezoid(q, s, axis=0) + [1, 2, 3]
    m_num = np.trapezoid(np.cross(np.column_stack([s, 0 * s, 0 * s]), q), s, axis=0)
    m_num = m_num + np.cross([2.0, 0, 0], [1, 2, 3]) + [4, 5, 6]
    np.testing.assert_allclose(force, -f_num, rtol=1e-9)
    np.testing.assert_allclose(moment, -m_num, rtol=1e-8)


def test_load_raises_if_position_is_outside_span():
    """A point load beyond the tip is refused with the span named."""
    with pytest.raises(LoadError, match=r"\[0, 3\] m"):
        CantileverLoad(L, forces=[[0, 1, 0]], force_positions=[3.5])


def test_stiffness_raises_if_not_positive():
    """EI ≤ 0 or NaN is refused."""
    with pytest.raises(LoadError, match="EI must be a positive number"):
        BeamStiffness(EI=0.0, EI_lateral=1.0)
    with pytest.raises(LoadError):
        BeamStiffness(EI=float("nan"), EI_lateral=1.0)


# -- internal forces ---------------------------------------------------------------------


def _random_load(rng: np.random.Generator, k: int = 4, j: int = 3) -> CantileverLoad:
    return CantileverLoad(
        L,
        q_root=rng.normal(0, 500, 3),
        q_tip=rng.normal(0, 500, 3),
        forces=rng.normal(0, 2000, (k, 3)),
        force_positions=rng.uniform(0, L, k),
        moments=rng.normal(0, 800, (j, 3)),
        moment_positions=rng.uniform(0, L, j),
    )


def _forces(load: CantileverLoad, x: object, inclusive: bool = True):
    return internal_forces(
        load.length,
        load.q_root,
        load.q_tip,
        load.forces,
        load.force_positions,
        load.moments,
        load.moment_positions,
        np.atleast_1d(np.asarray(x, dtype=float)),
        inclusive,
    )


def test_internal_forces_at_the_root_are_minus_the_root_reaction():
    """At x = 0 the outboard loads are every load: what the clamp holds, reversed."""
    rng = np.random.default_rng(7)
    for _ in range(5):
        load = _random_load(rng)
        f = _forces(load, 0.0)
        force, moment = root_reaction(load)
        np.testing.assert_allclose(f.force[0], -force, rtol=1e-12, atol=1e-9)
        np.testing.assert_allclose(f.moment[0], -moment, rtol=1e-12, atol=1e-9)


def test_internal_forces_balance_the_outboard_part_by_quadrature():
    """Equilibrium of the part from x to L, its line load integrated numerically."""
    rng = np.random.default_rng(11)
    load = _random_load(rng)
    for x in (0.0, 0.37, 1.5, 2.9):
        xi = np.linspace(x, L, 200_001)
        q = load.q_root + np.outer(xi / L, load.q_tip - load.q_root)
        lever = np.stack([xi - x, 0 * xi, 0 * xi], axis=1)
        force = np.trapezoid(q, xi, axis=0)
        moment = np.trapezoid(np.cross(lever, q), xi, axis=0)
        out = load.force_positions > x
        force = force + load.forces[out].sum(0)
        arm = np.zeros((out.sum(), 3))
        arm[:, 0] = load.force_positions[out] - x
        moment = moment + np.cross(arm, load.forces[out]).sum(0)
        moment = moment + load.moments[load.moment_positions > x].sum(0)
        f = _forces(load, x)
        np.testing.assert_allclose(f.force[0], force, rtol=1e-9, atol=1e-6)
        np.testing.assert_allclose(f.moment[0], moment, rtol=1e-9, atol=1e-6)


def test_textbook_moments_and_axial_force():
    """Uniform q: M = q(L − x)²/2; tip force P: M = P(L − x); axial F at a: N = F inboard."""
    q, p, n = 1200.0, 5000.0, -3000.0
    x = np.array([0.0, 1.0, 2.5])
    f = _forces(CantileverLoad(L, q_root=[0, q, 0], q_tip=[0, q, 0]), x)
    np.testing.assert_allclose(f.M, q * (L - x) ** 2 / 2, rtol=1e-12)
    np.testing.assert_allclose(f.force[:, 1], q * (L - x), rtol=1e-12)
    f = _forces(CantileverLoad(L, forces=[[0, 0, p]], force_positions=[L]), x)
    np.testing.assert_allclose(f.M_lateral, -p * (L - x), rtol=1e-12)
    f = _forces(CantileverLoad(L, forces=[[n, 0, 0]], force_positions=[2.0]), x)
    np.testing.assert_allclose(f.N, [n, n, 0.0], rtol=1e-12)
    assert not f.M.any() and not f.M_lateral.any()


def test_a_point_moment_is_a_step_of_the_moment_at_its_section():
    """Just inboard of a point moment it counts, just outboard it does not."""
    m = np.array([10.0, -20.0, 30.0])
    load = CantileverLoad(L, moments=[m], moment_positions=[1.2])
    inboard = _forces(load, 1.2, inclusive=True).moment[0]
    outboard = _forces(load, 1.2, inclusive=False).moment[0]
    np.testing.assert_allclose(inboard - outboard, m, rtol=1e-12)


def test_internal_forces_take_a_leading_pose_axis():
    """Many load cases at once give each one's forces."""
    rng = np.random.default_rng(3)
    loads = [_random_load(rng) for _ in range(4)]
    x = rng.uniform(0, L, (4, 6))
    batch = internal_forces(
        L,
        np.array([ld.q_root for ld in loads]),
        np.array([ld.q_tip for ld in loads]),
        np.array([ld.forces for ld in loads]),
        np.array([ld.force_positions for ld in loads]),
        np.array([ld.moments for ld in loads]),
        np.array([ld.moment_positions for ld in loads]),
        x,
    )
    for i, ld in enumerate(loads):
        one = _forces(ld, x[i])
        np.testing.assert_allclose(batch.force[i], one.force, rtol=1e-13)
        np.testing.assert_allclose(batch.moment[i], one.moment, rtol=1e-13)
