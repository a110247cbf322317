"""Cantilever closed forms of boomkit.beam against textbook cases and numerical integration."""

from __future__ import annotations

import numpy as np
import pytest

from boomkit.beam import BeamStiffness, CantileverLoad, response, root_reaction, tip_response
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
