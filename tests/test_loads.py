"""Out-of-plane loads: wind and a tip force, against a PyNite frame model in both planes."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from checks import assert_beam_loads_balance
from conftest import ROOT
from fe_model import fe_boom_displacement

import boomkit
from boomkit.compensation import compensate

BOOMS = ["boom_24m_3r", "boom_36m_4r", "boom_52m_5rz"]
LOADS = [
    boomkit.Load(wind_pressure=250.0),
    boomkit.Load(wind_pressure=400.0, wind_direction=(0.4, 1.0, 0.2), payload=150.0),
    boomkit.Load(tip_force=(300.0, 800.0, -500.0)),
]


def _urdf(name: str) -> Path:
    """A bundled boom's URDF; the 36 m and 52 m booms as bundled before issue 19.

    The PyNite peer models uniform, moment-driven booms: the booms bundled now (tapered,
    cylinder-driven, compliant) are judged against OpenSees in test_bundled_fe.
    """
    legacy = ROOT / "tests" / "data" / "legacy" / f"{name}_uniform.urdf"
    return legacy if legacy.exists() else ROOT / "urdf" / f"{name}.urdf"


def _pose(boom: boomkit.Boom, luff: float) -> np.ndarray:
    n = len(boom.joint_names)
    return np.radians([0.0, luff, *([-20.0] * (n - 3)), 25.0])


@pytest.mark.parametrize("name", BOOMS)
@pytest.mark.parametrize("load", LOADS)
def test_deviation_in_both_planes_matches_fe(name, load):
    """Deviation under gravity plus wind or a lateral tip force equals the FE model's within 1 %."""
    boom = boomkit.load(_urdf(name))
    for luff in (10.0, 50.0):
        q = _pose(boom, luff)
        state = boom.pose(q, load=load)
        fe = fe_boom_displacement(boom, q, load)
        assert abs(fe[1]) > 0.005  # the lateral part is really exercised
        assert np.linalg.norm(state.deviation_vector - fe) < 0.01 * np.linalg.norm(fe)


@pytest.mark.parametrize("load", LOADS)
def test_beam_loads_balance_rnea_with_external_forces(boom, load):
    """With wind or a tip force, each link's loads still balance its joint's RNEA wrench."""
    q = np.radians([30, 20, -40, 10])
    assert_beam_loads_balance(boom, q, load, force_tol={"atol": 1e-7}, moment_tol={"atol": 1e-6})


def test_lateral_tip_force_torque_on_the_slewing_joint(boom):
    """A sideways tip force F adds F × horizontal reach to the slewing joint's holding torque."""
    q = np.radians([0, 20, -30, 10])
    force = 600.0
    state = boom.pose(q, load=boomkit.Load(tip_force=(0.0, force, 0.0)))
    reach = np.hypot(*state.endpoint_rigid[:2])
    assert state.static_torque[0] == pytest.approx(-force * reach, rel=1e-9)
    assert state.gravity_torque[0] == pytest.approx(0.0, abs=1e-6)


def test_wind_needs_a_side_area(write_urdf, cantilever_urdf):
    """A flexible link with no visual box and no side_area is refused under wind, by name."""
    boom = boomkit.load(write_urdf(cantilever_urdf()))
    with pytest.raises(boomkit.LoadError, match="side area of link.*arm"):
        boom.pose([0.0], load=boomkit.Load(wind_pressure=100.0))
    boom = boomkit.load(write_urdf(cantilever_urdf('EI="1e6" side_area="0.5"')))
    assert boom.pose([0.0], load=boomkit.Load(wind_pressure=100.0)).deviation_vector[1] > 0


@pytest.mark.parametrize("method", ["paper", "exact"])
def test_slewing_joint_takes_the_lateral_error(boom, method):
    """Under wind, compensation turns the slewing joint and removes the sideways deviation."""
    q = np.radians([15, 5, -5, 35])
    load = boomkit.Load(wind_pressure=300.0)
    state = boom.pose(q, load=load)
    lateral = np.array([-np.sin(q[0]), np.cos(q[0]), 0.0])
    assert state.deviation_vector @ lateral > 0.04
    comp = compensate(boom, q, method, load=load)
    assert comp.dq[0] < 0  # turned into the wind
    assert abs((comp.endpoint_compensated - comp.endpoint_target) @ lateral) < 2e-3
    if method == "exact":
        assert comp.residual < 1e-6


def test_bad_wind_is_refused():
    """A zero wind direction or a negative pressure is refused."""
    with pytest.raises(boomkit.LoadError, match="non-zero 3-vector"):
        boomkit.Load(wind_pressure=10, wind_direction=(0, 0, 0))
    with pytest.raises(boomkit.LoadError, match="wind pressure must be ≥ 0"):
        boomkit.Load(wind_pressure=-1)
