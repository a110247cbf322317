"""The engine: the vectorised path against Boom.pose, and both against Pinocchio."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest
from checks import deflected_model

import boomkit
from boomkit.compensation import compensate, compensate_batch
from boomkit.sensors import Inclinometers, estimate, read


def _poses(boom: boomkit.Boom, n: int, seed: int) -> np.ndarray:
    rng = np.random.default_rng(seed)
    return rng.uniform(
        np.maximum(boom.lower, -np.pi), np.minimum(boom.upper, np.pi), (n, boom.lower.size)
    )


#: Every kind of load, alone and together.
LOADS = [
    None,
    boomkit.Load(density=11116, payload=250.0, line_mass=29.5),
    boomkit.Load(wind_pressure=250.0, wind_direction=(0.3, 1.0, 0.0)),
    boomkit.Load(tip_force=(800.0, -1500.0, -2500.0)),
    boomkit.Load(density=8000, payload=100, line_mass=10, wind_pressure=120, tip_force=(0, 400, 0)),
]


def _relclose(a: np.ndarray, b: np.ndarray, rtol: float = 1e-12) -> None:
    scale = max(float(np.abs(b).max()), 1e-300)
    assert np.abs(np.asarray(a) - np.asarray(b)).max() <= rtol * scale


@pytest.mark.parametrize("load", LOADS)
@pytest.mark.parametrize("urdf", ["boom_24m_3r", "boom_36m_4r", "boom_52m_5rz"])
def test_study_path_equals_boom_pose_on_every_load_kind(urdf, load):
    """Boom.study (vectorised backend) gives Boom.pose's (Pinocchio) numbers to 1e-12."""
    from conftest import ROOT

    boom = boomkit.load(ROOT / "urdf" / f"{urdf}.urdf")
    q = _poses(boom, 12, seed=21)
    arrays, _ = boom.study(q, load=load, methods=())
    state = boom.engine(load).evaluate(q)
    for k, qk in enumerate(q):
        ref = boom.pose(qk, load=load)
        _relclose(arrays.endpoint_rigid[k], ref.endpoint_rigid)
        _relclose(arrays.deviation_vector[k], ref.deviation_vector)
        _relclose(arrays.gravity_torque[k], ref.gravity_torque)
        _relclose(arrays.static_torque[k], ref.static_torque)
        _relclose(state.oMi_deflected[k], ref.oMi_deflected)
        _relclose(state.joint_wrench[k], ref.joint_wrench)
        for i, link in enumerate(ref.links):
            assert arrays.tip_rotation[k, i] == pytest.approx(link.tip_rotation, rel=1e-12)


def test_vector_path_equals_pose_on_a_third_party_urdf(ur5_urdf, ur5_beams):
    """The UR5 with a side file and a payload: the vectorised engine agrees with Boom.pose."""
    boom = boomkit.load(ur5_urdf, beams=ur5_beams)
    load = boomkit.Load(payload=2.0)
    q = _poses(boom, 20, seed=22)
    arrays, _ = boom.study(q, load=load, methods=())
    for k, qk in enumerate(q):
        ref = boom.pose(qk, load=load)
        _relclose(arrays.endpoint_deflected[k], ref.endpoint_deflected)
        _relclose(arrays.gravity_torque[k], ref.gravity_torque)


@pytest.mark.parametrize("load", [None, LOADS[2], LOADS[3]])
def test_deflected_chain_is_pinocchios_forward_kinematics_of_the_bent_model(boom, load):
    """Every joint and frame of the engine's bent chain equals Pinocchio's FK of a bent model."""
    for qk in _poses(boom, 6, seed=23):
        state = boom.pose(qk, load=load)
        model, data = deflected_model(boom, state)
        for i in range(model.njoints):
            np.testing.assert_allclose(state.oMi_deflected[i], data.oMi[i].homogeneous, atol=1e-12)
        for i in range(len(model.frames)):
            np.testing.assert_allclose(state.oMf_deflected[i], data.oMf[i].homogeneous, atol=1e-12)


def test_jacobian_equals_pinocchio_on_the_deflected_model(boom):
    """The frozen-deflection Jacobian is Pinocchio's frame Jacobian of the bent model."""
    engine = boom.engine()
    q = _poses(boom, 10, seed=23)
    jac = engine.jacobian(engine.evaluate(q))
    fid = boom.boom_model.frame_id(boom.default_frame)
    for k, qk in enumerate(q):
        model, data = deflected_model(boom, boom.pose(qk))
        ref = pin.computeFrameJacobian(model, data, qk, fid, pin.LOCAL_WORLD_ALIGNED)
        np.testing.assert_allclose(jac[k], ref, atol=1e-11)


def _jacobian_sums(p_e: np.ndarray, oMi: np.ndarray, engine) -> np.ndarray:
    """The sums boomkit/_chain.c's jacobian documents, in numpy elementwise."""
    jac = np.zeros((p_e.shape[0], 6, engine.nv))
    for i in range(1, engine.nj):
        rot, col = oMi[:, i, :3, :3], engine.column[i]
        a = engine.subspace[i, 3:] if engine.revolute[i] else engine.subspace[i, :3]
        w = (rot[..., 0] * a[0] + rot[..., 1] * a[1]) + rot[..., 2] * a[2]
        if not engine.revolute[i]:
            jac[:, :3, col] = w
            continue
        lever = p_e - oMi[:, i, :3, 3]
        jac[:, 0, col] = w[:, 1] * lever[:, 2] - w[:, 2] * lever[:, 1]
        jac[:, 1, col] = w[:, 2] * lever[:, 0] - w[:, 0] * lever[:, 2]
        jac[:, 2, col] = w[:, 0] * lever[:, 1] - w[:, 1] * lever[:, 0]
        jac[:, 3:, col] = w
    return jac


@pytest.mark.parametrize("backend", ["vector", "pinocchio"])
def test_jacobian_is_the_kernels_documented_sums_bit_for_bit(boom, backend):
    """The endpoint Jacobian is w = R a, (w × (p − t), w), summed as documented, to the bit."""
    engine = boom.engine(boomkit.Load(wind_pressure=250.0), None, backend)
    state = engine.evaluate(_poses(boom, 40, seed=31))
    for p_e, oMi in (
        (state.endpoint_deflected, state.oMi_deflected),
        (state.endpoint_rigid, state.oMi_rigid),
    ):
        got = engine.chain_jacobian(p_e, oMi)
        want = _jacobian_sums(p_e, oMi, engine)
        assert np.array_equal(got.view(np.int64), want.view(np.int64))


@pytest.mark.parametrize("backend", ["vector", "pinocchio"])
@pytest.mark.parametrize(
    ("luff", "extend"),
    [("0 -1 0", "1 0 0"), ("0 -0.6 0.8", "0.8 0.6 0")],
    ids=["coordinate-axes", "oblique-axes"],
)
def test_rigid_jacobian_with_a_prismatic_joint_is_pinocchios(
    slewing_arm_urdf, write_urdf, backend, luff, extend
):
    """Every joint's column, revolute and prismatic, on coordinate or oblique axes: Pinocchio's."""
    boom = boomkit.load(write_urdf(slewing_arm_urdf(luff, extend), "arm.urdf"))
    engine = boom.engine(None, None, backend)
    q = np.array([[0.3, 0.2, 0.0], [-1.0, 0.9, 1.5], [2.0, -0.4, 0.7]])
    jac = engine.jacobian(engine.evaluate(q), deflected=False)
    fid = boom.boom_model.frame_id(boom.default_frame)
    data = boom.model.createData()
    for k, qk in enumerate(q):
        ref = pin.computeFrameJacobian(boom.model, data, qk, fid, pin.LOCAL_WORLD_ALIGNED)
        np.testing.assert_allclose(jac[k], ref, atol=1e-12)


@pytest.mark.parametrize("method", ["paper", "exact", "none"])
def test_batch_compensation_equals_per_pose(boom, method):
    """Batched commands equal compensate()'s, including a pose clamped at a joint limit."""
    q = np.vstack([_poses(boom, 15, seed=24), np.radians([[0, 5, -5, 40]])])
    batch = compensate_batch(boom.engine(), q, method)
    for k, qk in enumerate(q):
        ref = compensate(boom, qk, method, allow_outside_limits=True)
        np.testing.assert_allclose(batch.q_command[k], ref.q_command, atol=1e-11)
        assert batch.residual[k] == pytest.approx(ref.residual, abs=1e-11)
        assert tuple(np.array(boom.joint_names)[batch.limited[k]]) == ref.limited
        assert bool(batch.unmet_orientation[k]) == ("orientation" in ref.unmet)


def test_a_poses_command_does_not_depend_on_its_batch(boom):
    """One pose alone and among near-singular neighbours gets the very same command."""
    pose = np.radians([[0, 30, -60, 20]])
    neighbours = np.radians(
        [
            [0, 40, 0, 0],  # stretched: the rigid position Jacobian is singular
            [0, 85, -175, -175],  # folded tight, the endpoint near the slewing axis
            [0, 0, 0, 0],
            [120, 60, -150, -100],
        ]
    )
    engine = boom.engine()
    alone = compensate_batch(engine, pose, "exact")
    together = compensate_batch(engine, np.vstack([neighbours[:2], pose, neighbours[2:]]), "exact")
    np.testing.assert_array_equal(together.q_command[2], alone.q_command[0])
    assert together.iterations[2] == alone.iterations[0]


def test_sensor_slopes_are_the_inclinometer_gammas(boom):
    """Own slopes at the sensor fractions equal the inclinometer γ of the per-pose path."""
    sensors = Inclinometers()
    q = _poses(boom, 5, seed=25)
    state = boom.engine().evaluate(q, sensor_fractions=sensors.fractions)
    for k, qk in enumerate(q):
        ref = boom.pose(qk)
        for i, readings in enumerate(read(boom, ref, sensors)):
            np.testing.assert_allclose(state.slopes[k, i], readings.gamma, atol=1e-12)
            assert estimate(ref.links[i], readings).fit != 0


def test_boom_study_is_the_batched_api(boom):
    """Boom.study returns the per-pose arrays and each method's compensation, in chunks."""
    q = _poses(boom, 12, seed=26)
    arrays, comps = boom.study(q, methods=("paper", "exact"))
    chunked, comps_chunked = boom.study(q, methods=("paper", "exact"), chunk=5)
    assert arrays.endpoint_deflected.shape == (12, 3)
    assert set(comps) == {"paper", "exact"} and comps["exact"].residual.max() < 1e-6
    np.testing.assert_array_equal(chunked.endpoint_deflected, arrays.endpoint_deflected)
    np.testing.assert_array_equal(comps_chunked["exact"].q_command, comps["exact"].q_command)
    np.testing.assert_allclose(arrays.deviation, [boom.pose(qk).deviation for qk in q], rtol=1e-12)


@pytest.mark.parametrize(
    ("q", "error", "message"),
    [
        (np.zeros((3, 3)), boomkit.PoseError, "expected poses of 4 joint values"),
        (np.array([[0, 0.1, np.nan, 0]]), boomkit.PoseError, "pose 0: joint value of j2"),
        (np.array([[0, 0.1, -0.1, 0], [0, 2.0, -0.1, 0]]), boomkit.JointLimitError, "j1"),
    ],
)
def test_boom_study_refuses_invalid_poses(boom, q, error, message):
    """Boom.study checks the count, finiteness and joint ranges like Boom.pose does."""
    with pytest.raises(error, match=message):
        boom.study(q)


@pytest.mark.parametrize("q", [np.array([[0.0, 0.1, np.nan, 0.0]]), np.zeros((2, 3))])
def test_engine_refuses_nan_and_wrong_shapes(boom, q):
    """The engine itself raises for a NaN or a wrong count instead of returning NaN."""
    with pytest.raises(boomkit.PoseError):
        boom.engine().evaluate(q)


def test_one_boom_serves_several_threads(boom):
    """Poses evaluated from four threads at once equal the same poses evaluated in turn."""
    from concurrent.futures import ThreadPoolExecutor

    q = _poses(boom, 16, seed=27)
    expected = [boom.pose(qk).endpoint_deflected for qk in q]
    with ThreadPoolExecutor(4) as pool:
        got = list(pool.map(lambda qk: boom.pose(qk).endpoint_deflected, q))
    np.testing.assert_array_equal(np.array(got), np.array(expected))
