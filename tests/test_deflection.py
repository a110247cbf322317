"""The deflected chain against a PyNiteFEA frame model and hand calculations."""

from __future__ import annotations

import numpy as np
import pytest
from fe_model import fe_endpoint_displacement

import boomkit

G = 9.81  # [m/s²]


FE_CASES = [
    # (θ0, θ1, θ2, θ3) [deg], density [kg/m³], payload [kg]: the paper's six orientations,
    # then poses off the boom plane, folded, steep, loaded.
    ((0, 5, -5, 35), 7000, 0),
    ((0, 37, -5, 35), 7000, 0),
    ((0, 53, -5, 35), 7000, 0),
    ((0, 53, -73, -49), 7000, 0),
    ((0, 69, -73, -49), 7000, 0),
    ((0, 85, -73, -49), 7000, 0),
    ((40, 20, -30, 10), 7000, 0),
    ((-120, 60, -150, -100), 7000, 0),
    ((200, 10, -20, 30), 13959, 0),
    ((0, 0, 0, 0), 7000, 300),
]


@pytest.mark.parametrize(("q_deg", "density", "payload"), FE_CASES)
def test_deviation_matches_fe_frame_model(boom, q_deg, density, payload):
    """The endpoint deviation equals a PyNite frame model's within 1 %, in size and direction."""
    state = boom.pose(np.radians(q_deg), load=boomkit.Load(density=density, payload=payload))
    fe = fe_endpoint_displacement(boom, q_deg, density, payload)
    assert state.deviation == pytest.approx(np.linalg.norm(fe), rel=0.01)
    assert np.linalg.norm(state.deviation_vector - fe) < 0.01 * np.linalg.norm(fe)


@pytest.mark.parametrize(("q_deg", "density", "payload"), FE_CASES)
def test_opensees_frame_model_is_a_second_peer(boom, q_deg, density, payload):
    """An OpenSees frame of the same boom gives PyNite's answer, and so boomkit's within 1 %.

    The two FE models are built differently (PyNite's follows the paper's closed-form
    layout with one isotropic section per link, OpenSees's the URDF's rigid pose with
    both bending stiffnesses); in the boom plane they agree to 1e-6, off it to 0.01 %.
    """
    fe_opensees = pytest.importorskip(
        "fe_opensees", reason="OpenSeesPy needs Debian's libblas3 and liblapack3"
    )
    load = boomkit.Load(density=density, payload=payload)
    q = np.radians(q_deg)
    peer = fe_opensees.opensees_endpoint_displacement(boom, q, load)
    pynite = fe_endpoint_displacement(boom, q_deg, density, payload)
    assert np.linalg.norm(peer - pynite) < 1e-4 * np.linalg.norm(pynite)
    state = boom.pose(q, load=load)
    assert np.linalg.norm(state.deviation_vector - peer) < 0.01 * np.linalg.norm(peer)


def test_paper_pose_deviation_is_near_the_papers_177_mm(boom):
    """At (5°, −5°, 35°) the clamped Euler–Bernoulli chain gives about 179 mm (paper: 177 mm)."""
    state = boom.pose(np.radians([0, 5, -5, 35]))
    assert 0.170 < state.deviation < 0.190
    assert state.deviation_vector[2] < 0  # the boom sags


def test_single_horizontal_link_sags_qL4_over_8EI(write_urdf, cantilever_urdf):
    """One horizontal link under its own weight and a tip payload sags qL⁴/8EI + PL³/3EI."""
    mass, length, ei = 40.0, 3.0, 2.0e5
    boom = boomkit.load(write_urdf(cantilever_urdf(f'EI="{ei}"', mass, length)))
    state = boom.pose([0.0], load=boomkit.Load(payload=5.0))
    q = mass * G / length
    expected = q * length**4 / (8 * ei) + 5.0 * G * length**3 / (3 * ei)
    assert state.links[0].elastic_tip_displacement[2] == pytest.approx(-expected, rel=1e-12)
    # The endpoint moves on the arc of the bent tip: vertically by the deflection.
    assert state.deviation_vector[2] == pytest.approx(-expected, rel=1e-12)


def test_payload_on_straight_boom_adds_hand_calculated_sag(boom):
    """Straight and horizontal, a payload P adds Σ P·g[(Lt−xᵢ)³ − (Lt−xᵢ₊₁)³]/(3EIᵢ) of sag."""
    p = 400.0
    q = np.zeros(4)
    bare = boom.pose(q)
    loaded = boom.pose(q, load=boomkit.Load(payload=p))
    lengths = [f.length for f in boom.flex_links]
    total = sum(lengths)
    starts = np.concatenate([[0.0], np.cumsum(lengths)[:-1]])
    expected = sum(
        p * G * ((total - x0) ** 3 - (total - x0 - ln) ** 3) / (3 * f.spec.EI)
        for f, x0, ln in zip(boom.flex_links, starts, lengths, strict=True)
    )
    added = loaded.deviation_vector[2] - bare.deviation_vector[2]
    # The small-rotation composition adds only second-order terms (~θ² L) to the sag.
    assert added == pytest.approx(-expected, rel=1e-3)


def test_deflection_scales_linearly_with_density(boom):
    """Each link's own deflection is linear in density; the endpoint's is to first order."""
    q = np.radians([0, 30, -60, 20])
    a = boom.pose(q, load=boomkit.Load(density=7000))
    b = boom.pose(q, load=boomkit.Load(density=14000))
    for la, lb in zip(a.links, b.links, strict=True):
        np.testing.assert_allclose(
            lb.elastic_tip_displacement, 2 * la.elastic_tip_displacement, rtol=1e-9, atol=1e-15
        )
        assert lb.tip_rotation == pytest.approx(2 * la.tip_rotation, rel=1e-9)
    # Rotations of ~0.01 rad compose with second-order terms of relative size ~θ.
    assert b.deviation == pytest.approx(2 * a.deviation, rel=1e-2)


def test_rigid_link_without_beam_does_not_bend(write_urdf, cantilever_urdf):
    """A link without <beam> stays rigid: zero deviation."""
    body = cantilever_urdf().replace('<beam EI="1e6"/>', "")
    boom = boomkit.load(write_urdf(body))
    state = boom.pose([0.3])
    assert state.deviation == 0.0
    assert state.links == ()


def test_ur5_deflects_with_side_file(ur5_urdf, ur5_beams, tmp_path):
    """The UR5 with made-up stiffnesses deflects, and about twice as much when they are halved."""
    boom = boomkit.load(ur5_urdf, beams=ur5_beams)
    q = np.array([0.3, -1.0, 1.2, -0.5, 1.0, 0.2])
    state = boom.pose(q)
    assert [link.name for link in state.links] == ["upper_arm_link", "forearm_link"]
    assert state.deviation > 1e-3
    rigid = boomkit.load(ur5_urdf).pose(q)
    np.testing.assert_allclose(state.endpoint_rigid, rigid.endpoint_rigid, atol=1e-12)
    for link in state.links:
        assert np.linalg.norm(link.elastic_tip_displacement) > 0
    halved = tmp_path / "halved.toml"
    halved.write_text(
        "[upper_arm_link]\nEI = 1.0e3\nEI_lateral = 0.75e3\n"
        "[forearm_link]\nEI = 0.5e3\nEI_lateral = 4.0e2\nEA = 2.5e7\n"
    )
    soft = boomkit.load(ur5_urdf, beams=halved).pose(q)
    for a, b in zip(state.links, soft.links, strict=True):
        np.testing.assert_allclose(
            b.elastic_tip_displacement, 2 * a.elastic_tip_displacement, rtol=1e-9
        )
    assert soft.deviation == pytest.approx(2 * state.deviation, rel=2e-2)
