"""Second-order statics against a geometrically non-linear (corotational) OpenSees frame."""

from __future__ import annotations

import numpy as np
import pytest
from conftest import ROOT

import boomkit
from boomkit.compensation import compensate

fe_opensees = pytest.importorskip(
    "fe_opensees", reason="OpenSeesPy needs Debian's libblas3 and liblapack3"
)

#: 16 elements per link in 10 Newton load steps, as the issue's reference model.
ELEMENTS = 16

CONCRETE = 29.5  # [kg/m], 2400 kg/m³ in a 125 mm bore

#: (boom, joint angles [deg], load): extended, raised and folded poses, light and heavy.
CASES = [
    ("boom_24m_3r", (0, 5, -5, 35), boomkit.Load(density=7000)),
    ("boom_24m_3r", (0, 53, -5, 35), boomkit.Load(density=7000)),
    ("boom_24m_3r", (0, 37, -5, 35), boomkit.Load(density=19646)),
    ("boom_24m_3r", (0, 53, -5, 35), boomkit.Load(density=19646)),
    ("boom_24m_3r", (0, 53, -73, -49), boomkit.Load(density=19646)),
    ("boom_24m_3r", (0, 20, -30, 10), boomkit.Load(density=7000, payload=300)),
    ("boom_36m_4r", (0, 10, -10, -5, 20), boomkit.Load(line_mass=CONCRETE)),
    ("boom_36m_4r", (0, 60, -40, -30, -20), boomkit.Load(line_mass=CONCRETE, payload=200)),
    ("boom_36m_4r", (0, 80, -120, -90, -60), boomkit.Load()),
    ("boom_52m_5rz", (0, 75, -30, -20, -10, -10), boomkit.Load()),
    ("boom_52m_5rz", (0, 75, -30, -20, -10, -10), boomkit.Load(line_mass=CONCRETE)),
    ("boom_52m_5rz", (0, 5, -5, 5, -5, 5), boomkit.Load(wind_pressure=250)),
]


def _boom(name: str) -> boomkit.Boom:
    return boomkit.load(ROOT / "urdf" / f"{name}.urdf")


@pytest.mark.parametrize(("name", "q_deg", "load"), CASES)
def test_second_order_deviation_matches_corotational_fe(name, q_deg, load):
    """The deviation vector is within 0.1 % of the corotational FE's, or 0.2 mm."""
    boom = _boom(name)
    q = np.radians(q_deg)
    state = boom.pose(q, load=load, theory="second-order")
    fe = fe_opensees.opensees_endpoint_displacement(boom, q, load, ELEMENTS, corotational=True)
    assert state.theory == "second-order" and state.iterations >= 2
    miss = np.linalg.norm(state.deviation_vector - fe)
    assert miss < max(1e-3 * np.linalg.norm(fe), 2e-4)


def test_linear_theory_is_what_the_corotational_fe_shows_it_to_be():
    """First order under-predicts the heavy raised boom by millimetres; second order does not."""
    boom = _boom("boom_24m_3r")
    q, load = np.radians((0, 37, -5, 35)), boomkit.Load(density=19646)
    fe = fe_opensees.opensees_endpoint_displacement(boom, q, load, ELEMENTS, corotational=True)
    linear = boom.pose(q, load=load).deviation_vector
    second = boom.pose(q, load=load, theory="second-order").deviation_vector
    assert np.linalg.norm(linear - fe) > 5e-3
    assert np.linalg.norm(second - fe) < 1e-4
    assert np.linalg.norm(second) > np.linalg.norm(linear)  # the raised boom bends more


@pytest.mark.parametrize(
    ("name", "q_deg", "load"),
    [
        ("boom_24m_3r", (0, 37, -5, 35), boomkit.Load(density=19646)),
        ("boom_24m_3r", (0, 5, -5, 35), boomkit.Load(density=7000)),
        ("boom_52m_5rz", (0, 75, -30, -20, -10, -10), boomkit.Load(line_mass=CONCRETE)),
    ],
)
def test_second_order_exact_compensation_lands_on_target_in_the_fe(name, q_deg, load):
    """The corotational FE at the commanded angles puts the endpoint within 0.3 mm of target."""
    boom = _boom(name)
    q = np.radians(q_deg)
    comp = compensate(boom, q, "exact", load=load, theory="second-order")
    assert comp.theory == "second-order" and comp.residual < 1e-6
    fe = fe_opensees.opensees_endpoint_displacement(
        boom, comp.q_command, load, ELEMENTS, corotational=True
    )
    rigid = boom.pose(comp.q_command, load=load).endpoint_rigid
    assert np.linalg.norm(rigid + fe - comp.endpoint_target) < 3e-4


def test_second_order_study_equals_the_single_pose():
    """The vectorised second-order engine gives Boom.pose's second-order numbers."""
    boom = _boom("boom_36m_4r")
    rng = np.random.default_rng(61)
    q = rng.uniform(np.maximum(boom.lower, -np.pi), np.minimum(boom.upper, np.pi), (8, 5))
    load = boomkit.Load(line_mass=CONCRETE, wind_pressure=100)
    arrays, _ = boom.study(q, load=load, methods=(), theory="second-order")
    for k, qk in enumerate(q):
        ref = boom.pose(qk, load=load, theory="second-order")
        np.testing.assert_allclose(arrays.endpoint_deflected[k], ref.endpoint_deflected, atol=1e-9)


def test_a_boom_too_soft_for_second_order_is_refused(write_urdf, cantilever_urdf):
    """Past buckling the iteration diverges and the pose is refused with a clear message."""
    # A column 4° off vertical under a tip mass of 1.6 times its Euler load π²EI/4L²
    # (6.2 kN): linear statics give a plausible 0.19 m of sway, second order has none.
    body = cantilever_urdf(beam='EI="1e4"', mass=1.0, length=2.0)
    body += """
  <joint name="hang" type="fixed"><parent link="tip"/><child link="weight"/></joint>
  <link name="weight"><inertial><mass value="1000"/>
    <inertia ixx="1" ixy="0" ixz="0" iyy="1" iyz="0" izz="1"/></inertial></link>
"""
    boom = boomkit.load(write_urdf(body))
    assert 0.1 < boom.pose([1.5]).deviation < 0.3
    with pytest.raises(boomkit.BoomkitError, match="past buckling.*'arm', carries 1.59 times"):
        boom.pose([1.5], theory="second-order")
    # Exactly upright it has no sideways load to excite the buckling, and is refused alike.
    with pytest.raises(boomkit.BoomkitError, match="past buckling.*'arm', carries 1.59 times"):
        boom.pose([np.pi / 2], theory="second-order", allow_outside_limits=True)


def test_unknown_theory_is_refused(boom):
    """An unknown theory names the valid ones."""
    with pytest.raises(boomkit.BoomkitError, match="linear or second-order"):
        boom.pose(np.zeros(4), theory="third-order")
