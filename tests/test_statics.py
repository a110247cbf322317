"""Kinematics and statics against the paper's closed forms and Pinocchio's own results."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest
from checks import assert_beam_loads_balance

import boomkit

G = 9.81  # [m/s²], Pinocchio's default gravity
L1, L2, L3 = 11.204, 7.800, 4.982  # [m]


def paper_T05(q: np.ndarray) -> np.ndarray:
    """⁰₅T of the paper's section 2.2, transcribed entry by entry."""
    t0, t1, t2, t3 = q
    c0, s0, c1, s1 = np.cos(t0), np.sin(t0), np.cos(t1), np.sin(t1)
    c2, s2, c3, s3 = np.cos(t2), np.sin(t2), np.cos(t3), np.sin(t3)
    a = c0 * c1 * c2 - c0 * s1 * s2
    b = c0 * c1 * s2 + c0 * c2 * s1
    c = c1 * c2 * s0 - s0 * s1 * s2
    d = c1 * s0 * s2 + c2 * s0 * s1
    e = c1 * s2 + c2 * s1
    f = c1 * c2 - s1 * s2
    return np.array(
        [
            [c3 * a - s3 * b, -c3 * b - s3 * a, s0, L2 * a + L3 * (c3 * a - s3 * b) + c0 * c1 * L1],
            [
                c3 * c - s3 * d,
                -c3 * d - s3 * c,
                -c0,
                L3 * (c3 * c - s3 * d) + L2 * c + c1 * L1 * s0,
            ],
            [c3 * e + s3 * f, c3 * f - s3 * e, 0.0, L1 * s1 + L3 * (c3 * e + s3 * f) + L2 * e],
            [0, 0, 0, 1],
        ]
    )


def random_poses(boom: boomkit.Boom, n: int, seed: int) -> np.ndarray:
    rng = np.random.default_rng(seed)
    lo = np.maximum(boom.lower, -np.pi)
    hi = np.minimum(boom.upper, np.pi)
    return rng.uniform(lo, hi, size=(n, len(lo)))


def test_forward_kinematics_matches_paper_T05(boom):
    """end_outlet's placement equals the paper's ⁰₅T, its frame turned by Rx(−90°), at random q."""
    rx = pin.utils.rotate("x", -np.pi / 2)
    for q in random_poses(boom, 50, seed=1):
        state = boom.pose(q)
        T = paper_T05(q)
        oMf = state.oMf_rigid[boom.boom_model.frame_id("end_outlet")]
        np.testing.assert_allclose(oMf[:3, 3], T[:3, 3], atol=1e-10)
        np.testing.assert_allclose(oMf[:3, :3], T[:3, :3] @ rx, atol=1e-12)


def test_rigid_endpoint_at_paper_pose(boom):
    """At (0°, 5°, −5°, 35°) the rigid endpoint is (23.042, 0, 3.834) m, as the paper says."""
    state = boom.pose(np.radians([0, 5, -5, 35]))
    np.testing.assert_allclose(state.endpoint_rigid, [23.042, 0.0, 3.834], atol=5e-4)


def test_gravity_torque_matches_paper_equations_12_to_14(boom):
    """g(q) of the luffing joints equals τ1, τ2, τ3 of the paper's equations (12)–(14)."""
    m1, m2, m3 = (boom.link_mass(n) for n in ("boom1", "boom2", "boom3"))
    a1, a2, a3 = L1 / 2, L2 / 2, L3 / 2
    for q in random_poses(boom, 30, seed=2):
        _, t1, t2, t3 = q
        c1, c12, c123 = np.cos(t1), np.cos(t1 + t2), np.cos(t1 + t2 + t3)
        tau1 = (
            a1 * c1 * m1 * G
            + (L1 * c1 + a2 * c12) * m2 * G
            + (L1 * c1 + L2 * c12 + a3 * c123) * m3 * G
        )
        tau2 = a2 * c12 * m2 * G + (L2 * c12 + a3 * c123) * m3 * G
        tau3 = a3 * c123 * m3 * G
        state = boom.pose(q)
        np.testing.assert_allclose(state.gravity_torque[1:], [tau1, tau2, tau3], rtol=1e-10)
        assert state.gravity_torque[0] == pytest.approx(0.0, abs=1e-8)


def _beam_root_matches_joint_wrench(boom: boomkit.Boom, q: np.ndarray, load=None) -> None:
    tol = {"atol": 1e-8, "rtol": 1e-10}
    assert_beam_loads_balance(boom, q, load, force_tol=tol, moment_tol=tol)


def test_beam_loads_balance_the_rnea_joint_wrench(boom):
    """Each link's cantilever loads balance exactly the wrench its joint transmits (RNEA)."""
    for q in random_poses(boom, 10, seed=3):
        _beam_root_matches_joint_wrench(boom, q)
        _beam_root_matches_joint_wrench(
            boom, q, boomkit.Load(density=9000, payload=150, line_mass=29.5)
        )


def test_ur5_gravity_torque_equals_pinocchio(ur5_urdf):
    """The UR5 (third-party URDF) gives Pinocchio's own computeGeneralizedGravity torques."""
    boom = boomkit.load(ur5_urdf)
    model = pin.buildModelFromUrdf(str(ur5_urdf))
    data = model.createData()
    for q in random_poses(boom, 10, seed=4):
        expected = pin.computeGeneralizedGravity(model, data, q)
        np.testing.assert_allclose(boom.pose(q).gravity_torque, expected, rtol=1e-12, atol=1e-12)


def test_ur5_beam_loads_balance_rnea_with_off_axis_masses(ur5_urdf, ur5_beams):
    """With a side file, UR5 links (centres of mass off their spans) still balance RNEA exactly."""
    boom = boomkit.load(ur5_urdf, beams=ur5_beams)
    for q in random_poses(boom, 10, seed=5):
        _beam_root_matches_joint_wrench(boom, q)
        _beam_root_matches_joint_wrench(boom, q, boomkit.Load(payload=3.0))


def test_density_scales_mass_and_gravity_torque(boom):
    """A density case sets each link's mass to ρ·A·L, so the luffing torques scale with ρ."""
    q = np.radians([0, 20, -40, 10])
    base = boom.pose(q)
    dense = boom.pose(q, load=boomkit.Load(density=14000))
    # The URDF masses are 7000 kg/m³ × A × L, so doubling ρ doubles every torque.
    np.testing.assert_allclose(dense.gravity_torque[1:], 2 * base.gravity_torque[1:], rtol=1e-5)


def test_payload_adds_its_moment_to_every_joint(boom):
    """A payload P at the endpoint adds P·g times its horizontal lever to each luffing torque."""
    q = np.radians([30, 40, -60, 20])
    p = 250.0
    base = boom.pose(q)
    loaded = boom.pose(q, load=boomkit.Load(payload=p))
    tip = base.endpoint_rigid
    for k in (1, 2, 3):
        j = k + 1  # Pinocchio joint ids start at 1 for the slewing joint
        origin = base.oMi_rigid[j][:3, 3]
        lever = np.hypot(*(tip - origin)[:2])
        assert loaded.gravity_torque[k] - base.gravity_torque[k] == pytest.approx(
            p * G * lever, rel=1e-10
        )
