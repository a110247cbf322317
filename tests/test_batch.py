"""The batched kernel against the per-pose path and Pinocchio."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

import boomkit
from boomkit.batch import BatchKernel
from boomkit.compensation import compensate
from boomkit.sensors import Inclinometers, estimate, read


def _poses(boom: boomkit.Boom, n: int, seed: int) -> np.ndarray:
    rng = np.random.default_rng(seed)
    return rng.uniform(
        np.maximum(boom.lower, -np.pi), np.minimum(boom.upper, np.pi), (n, boom.lower.size)
    )


LOADS = [None, boomkit.Load(density=11116, payload=250.0, line_mass=29.5)]


@pytest.mark.parametrize("load", LOADS)
def test_batch_equals_pose_on_the_boom(boom, load):
    """Endpoints, torques and each link's own tip response equal Boom.pose's to 1e-9."""
    q = _poses(boom, 40, seed=21)
    state = BatchKernel(boom, load).evaluate(q)
    for k, qk in enumerate(q):
        ref = boom.pose(qk, load=load)
        np.testing.assert_allclose(state.endpoint_rigid[k], ref.endpoint_rigid, atol=1e-12)
        np.testing.assert_allclose(state.endpoint_deflected[k], ref.endpoint_deflected, atol=1e-9)
        np.testing.assert_allclose(
            state.gravity_torque[k], ref.gravity_torque, rtol=1e-12, atol=1e-9
        )
        np.testing.assert_allclose(state.oMi_deflected[k], ref.oMi_deflected, atol=1e-9)
        for i, link in enumerate(ref.links):
            assert state.tip_rotation[k, i] == pytest.approx(link.tip_rotation, abs=1e-12)


def test_batch_equals_pose_on_a_third_party_urdf(ur5_urdf, ur5_beams):
    """The UR5 with a side file and a payload: the batch agrees with the per-pose path."""
    boom = boomkit.load(ur5_urdf, beams=ur5_beams)
    load = boomkit.Load(payload=2.0)
    q = _poses(boom, 20, seed=22)
    state = BatchKernel(boom, load).evaluate(q)
    for k, qk in enumerate(q):
        ref = boom.pose(qk, load=load)
        np.testing.assert_allclose(state.endpoint_deflected[k], ref.endpoint_deflected, atol=1e-9)
        np.testing.assert_allclose(state.gravity_torque[k], ref.gravity_torque, atol=1e-9)


def test_batch_jacobian_equals_pinocchio_on_the_deflected_model(boom):
    """The batch's frozen-deflection Jacobian is Pinocchio's frame Jacobian of the bent model."""
    kernel = BatchKernel(boom)
    q = _poses(boom, 10, seed=23)
    jac = kernel.jacobian(kernel.evaluate(q))
    case = boom.case()
    for k, qk in enumerate(q):
        boom.deflected_frame(qk)
        ref = pin.computeFrameJacobian(
            case.deflector.model,
            case.deflector.data,
            boom.to_pinocchio(qk),
            case.statics.frame_id,
            pin.LOCAL_WORLD_ALIGNED,
        )
        np.testing.assert_allclose(jac[k], ref, atol=1e-9)


@pytest.mark.parametrize("method", ["paper", "exact", "none"])
def test_batch_compensation_equals_per_pose(boom, method):
    """Batched commands equal compensate()'s, including a pose clamped at a joint limit."""
    q = np.vstack([_poses(boom, 15, seed=24), np.radians([[0, 5, -5, 40]])])
    batch = BatchKernel(boom).compensate(q, method)
    for k, qk in enumerate(q):
        ref = compensate(boom, qk, method, allow_outside_limits=True)
        np.testing.assert_allclose(batch.q_command[k], ref.q_command, atol=1e-9)
        assert batch.residual[k] == pytest.approx(ref.residual, abs=1e-9)
        assert tuple(np.array(boom.joint_names)[batch.limited[k]]) == ref.limited
        assert bool(batch.unmet_orientation[k]) == ("orientation" in ref.unmet)


def test_batch_slopes_feed_the_same_fit_as_the_sensor_module(boom):
    """Own slopes at the sensor fractions equal the inclinometer γ of the per-pose path."""
    sensors = Inclinometers()
    q = _poses(boom, 5, seed=25)
    state = BatchKernel(boom, sensor_fractions=sensors.fractions).evaluate(q)
    for k, qk in enumerate(q):
        ref = boom.pose(qk)
        for i, readings in enumerate(read(boom, ref, sensors)):
            np.testing.assert_allclose(state.slopes[k, i], readings.gamma, atol=1e-12)
            assert estimate(ref.links[i], readings).fit != 0


def test_boom_study_is_the_batched_api(boom):
    """Boom.study returns the kernel's state and each method's compensation."""
    q = _poses(boom, 12, seed=26)
    state, comps = boom.study(q, methods=("paper", "exact"))
    assert state.endpoint_deflected.shape == (12, 3)
    assert set(comps) == {"paper", "exact"} and comps["exact"].residual.max() < 1e-6
    np.testing.assert_allclose(state.deviation, [boom.pose(qk).deviation for qk in q], atol=1e-12)
