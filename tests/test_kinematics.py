"""The vectorised kinematic backend against Pinocchio, pose by pose."""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin
import pytest
from checks import compose_sums

from boomkit.kinematics import PinocchioKinematics, VectorKinematics, exp3, log3

BUNDLED = ["urdf/boom_24m_3r.urdf", "urdf/boom_36m_4r.urdf", "urdf/boom_52m_5rz.urdf"]
THIRD_PARTY = [
    "ur_description/urdf/ur5_robot.urdf",
    "panda_description/urdf/panda.urdf",
    "solo_description/robots/solo12.urdf",
    "a1_description/urdf/a1.urdf",
]


def _models(robots_dir):
    from conftest import ROOT

    for path in BUNDLED:
        yield path, pin.buildModelFromUrdf(str(ROOT / path))
    for path in THIRD_PARTY:
        yield path, pin.buildModelFromUrdf(str(robots_dir / path))


def _close(a: np.ndarray, b: np.ndarray, what: str) -> None:
    """Equal to 1e-10 relative to the largest magnitude of the reference."""
    scale = max(float(np.abs(b).max()), 1.0)
    assert np.abs(a - b).max() <= 1e-10 * scale, what


def test_vector_backend_equals_pinocchio_on_every_robot(robots_dir):
    """Placements, g(q), static torques with external wrenches and joint wrenches to 1e-10."""
    rng = np.random.default_rng(41)
    for path, model in _models(robots_dir):
        ref, vec = PinocchioKinematics(model), VectorKinematics(model)
        q = rng.uniform(-2.5, 2.5, (25, model.nv))
        fext = rng.normal(0.0, 500.0, (25, model.njoints, 6))
        li_r, o_r = ref.placements(q)
        li_v, o_v = vec.placements(q)
        _close(li_v, li_r, f"{path} liMi")
        _close(o_v, o_r, f"{path} oMi")
        for external in (None, fext):
            g_r, s_r, w_r = ref.statics(q, li_r, o_r, external)
            g_v, s_v, w_v = vec.statics(q, li_v, o_v, external)
            _close(g_v, g_r, f"{path} g(q)")
            _close(s_v, s_r, f"{path} static torque")
            _close(w_v, w_r, f"{path} joint wrench")


def test_pinocchio_backend_is_pinocchio(boom):
    """The reference backend's g(q) is computeGeneralizedGravity, its oMi Pinocchio's FK."""
    model = boom.model
    data = model.createData()
    q = np.radians([[10, 20, -30, 40]])
    liMi, oMi = PinocchioKinematics(model).placements(q)
    gravity, _, _ = PinocchioKinematics(model).statics(q, liMi, oMi, None)
    pin.forwardKinematics(model, data, q[0])
    np.testing.assert_allclose(oMi[0, 3], data.oMi[3].homogeneous, atol=1e-15)
    np.testing.assert_allclose(
        gravity[0], pin.computeGeneralizedGravity(model, data, q[0]), rtol=1e-14
    )


def test_continuous_joints_take_one_angle(write_urdf):
    """A continuous joint (nq = 2 in Pinocchio) is one angle in both backends."""
    path = write_urdf(
        """
  <link name="base"/>
  <joint name="spin" type="continuous"><parent link="base"/><child link="arm"/>
    <axis xyz="0 0 1"/></joint>
  <link name="arm"><inertial><origin xyz="1 0 0"/><mass value="3"/>
    <inertia ixx="1" ixy="0" ixz="0" iyy="1" iyz="0" izz="1"/></inertial></link>
  <joint name="lift" type="revolute"><parent link="arm"/><child link="fore"/>
    <origin xyz="2 0 0"/><axis xyz="0 1 0"/>
    <limit lower="-2" upper="2" effort="1" velocity="1"/></joint>
  <link name="fore"><inertial><origin xyz="0.5 0 0"/><mass value="2"/>
    <inertia ixx="1" ixy="0" ixz="0" iyy="1" iyz="0" izz="1"/></inertial></link>
"""
    )
    model = pin.buildModelFromUrdf(str(path))
    assert model.nq == 3 and model.nv == 2
    q = np.array([[0.7, -0.4], [3.0, 1.2]])
    ref, vec = PinocchioKinematics(model), VectorKinematics(model)
    li_r, o_r = ref.placements(q)
    li_v, o_v = vec.placements(q)
    np.testing.assert_allclose(o_v, o_r, atol=1e-12)
    np.testing.assert_allclose(
        vec.statics(q, li_v, o_v, None)[0], ref.statics(q, li_r, o_r, None)[0], atol=1e-12
    )


def test_exp3_is_the_chains_rodrigues_bit_for_bit():
    """kinematics.exp3 is the engine's own Rodrigues: the section transforms' rotations."""
    from boomkit.deflection import section_placements

    rng = np.random.default_rng(43)
    r = rng.normal(size=(1, 400, 3)) * 10.0 ** rng.uniform(-10, 0.5, (1, 400, 1))
    placed = section_placements(np.tile([1.0, 0.0, 0.0], (400, 1)), np.zeros((1, 400)), 0 * r, r)
    got = exp3(r[0])
    np.testing.assert_array_equal(got.view(np.uint64), placed[0, :, :3, :3].view(np.uint64))
    np.testing.assert_array_equal(exp3(r[0, :1])[0], got[0])  # one as among many


@pytest.mark.parametrize("angle", [0.0, 1e-9, 1e-3, 1.0, 3.0])
def test_exp3_and_log3_are_pinocchios(angle):
    """The batched rotation maps equal Pinocchio's exp3 and log3."""
    rng = np.random.default_rng(42)
    axes = rng.normal(size=(5, 3))
    vectors = angle * axes / np.linalg.norm(axes, axis=1, keepdims=True)
    rotations = exp3(vectors)
    for v, rot in zip(vectors, rotations, strict=True):
        np.testing.assert_allclose(rot, pin.exp3(v), atol=1e-15)
        np.testing.assert_allclose(log3(rot[None])[0], pin.log3(rot), atol=1e-12)


def test_batch_helpers_are_numpys_own_numbers_bit_for_bit():
    """The batch forms of norms and Rodrigues change no bit.

    Each is held to the numpy expression it replaces, on batches large enough to take
    the batch form, with signed zeros among the inputs (a sum of −0s is +0 in numpy's
    reduction).
    """
    from boomkit.kinematics import lengths

    rng = np.random.default_rng(20)
    a = rng.normal(size=(700, 3, 3)) * np.exp(rng.normal(size=(700, 3, 3)) * 4)
    a[::5] = -0.0
    a[1::7, :, 2] = 0.0
    b = rng.normal(size=(3, 3))
    b[1, 1] = -0.0
    bits = np.uint64
    for v, axis in ((a, 2), (a[:, 0], 1), (a[:, :, 0], -1), (a.transpose(1, 0, 2)[..., 0], 0)):
        np.testing.assert_array_equal(
            lengths(v, axis).view(bits), np.linalg.norm(v, axis=axis).view(bits)
        )
    r = rng.normal(size=(700, 3)) * 0.01
    r[::9] *= 1e-9  # below the series' threshold: the whole batch takes the series branch
    big = r[1::9]
    np.testing.assert_array_equal(exp3(big).view(bits), exp3(r)[1::9].view(bits))


def test_log3_is_its_formula_bit_for_bit():
    """The compiled log3 is its documented formula, the C library's arccos and sin, bit for bit.

    For one matrix and batches, angles from 1e-12 rad (the series) to 3 rad, matrices that
    are no rotations (every number a path), signed zeros, strided views; and it gives back
    the rotation vector that exp3 turned into the matrix.
    """

    def formula(r: np.ndarray) -> np.ndarray:
        trace = (r[0, 0] + r[1, 1]) + r[2, 2]
        cos = min(max((trace - 1.0) / 2.0, -1.0), 1.0)
        theta = math.acos(cos)  # the C library's, as the kernel's
        factor = 0.5 + theta * theta / 12.0 if theta < 1e-8 else theta / (2.0 * math.sin(theta))
        vee = (r[2, 1] - r[1, 2], r[0, 2] - r[2, 0], r[1, 0] - r[0, 1])
        return np.array([factor * v for v in vee])

    rng = np.random.default_rng(21)
    bits = np.uint64
    for n in (1, 2, 5, 9, 700):
        for scale in (1e-12, 1e-6, 1e-3, 1.0, 3.0):
            vectors = rng.normal(size=(n, 3)) * scale
            rot = exp3(vectors)
            # Angles of a radian or so, below π: the rotation vector itself (small angles
            # lose digits to arccos near 1, this formula's known limit).
            turn = (np.linalg.norm(vectors, axis=1) < 3.0) & (scale == 1.0)
            np.testing.assert_allclose(log3(rot[turn]), vectors[turn], rtol=1e-9, atol=1e-15)
            other = rot + rng.normal(size=rot.shape) * 1e-3
            other[::3] = -0.0
            for x in (rot, other, rot.transpose(0, 2, 1), np.stack([rot, other], axis=1)):
                want = np.array([formula(m) for m in x.reshape(-1, 3, 3)]).reshape(x.shape[:-1])
                np.testing.assert_array_equal(log3(x).view(bits), want.view(bits))


_products = compose_sums  # compose44 of _kernels.h


@pytest.mark.parametrize("path", BUNDLED)
def test_vector_placements_are_the_chain_of_products_bit_for_bit(path):
    """Each joint's fixed placement times its motion, then its parent's: the kernel's sums.

    The compiled kernel (``boomkit/_kernels.c``) sums every product left to right, with
    no fused multiply-add; this holds it to those sums written out in numpy, bit for
    bit, one pose and a batch alike.
    """
    from conftest import ROOT

    model = pin.buildModelFromUrdf(str(ROOT / path))
    kin = VectorKinematics(model)
    rng = np.random.default_rng(3)
    q = rng.uniform(-3.0, 3.0, size=(600, model.nv))
    q[::4] = 0.0
    liMi, oMi = kin.placements(q)
    value = q[:, kin.column[1:]]
    for i in range(1, kin.nj):
        a = kin.subspace[i, 3:]
        skew = np.array([[0, -a[2], a[1]], [a[2], 0, -a[0]], [-a[1], a[0], 0]])
        skew2 = np.zeros((3, 3))
        for r in range(3):
            for c in range(3):
                skew2[r, c] = (skew[r, 0] * skew[0, c] + skew[r, 1] * skew[1, c]) + skew[
                    r, 2
                ] * skew[2, c]
        s, c1 = np.sin(value[:, i - 1]), 1.0 - np.cos(value[:, i - 1])
        motion = np.zeros((q.shape[0], 4, 4))
        motion[:, 3, 3] = 1.0
        motion[:, :3, :3] = (np.eye(3) + s[:, None, None] * skew) + c1[:, None, None] * skew2
        want = _products(kin.placement0[i], motion)
        np.testing.assert_array_equal(liMi[:, i].view(np.uint64), want.view(np.uint64))
        chain = _products(oMi[:, kin.parents[i]], liMi[:, i])
        np.testing.assert_array_equal(oMi[:, i].view(np.uint64), chain.view(np.uint64))
    one = np.concatenate([kin.placements(q[k : k + 1])[1] for k in (0, 1, 599)])
    np.testing.assert_array_equal(one.view(np.uint64), oMi[[0, 1, 599]].view(np.uint64))


def test_frame_errors_are_the_differences_and_the_relative_rotation():
    """e_p = p_t − p and e_o = log3(r_t rᵀ), with their lengths, pose by pose as in a batch."""
    from boomkit.kinematics import frame_errors

    rng = np.random.default_rng(8)
    n = 50
    r_t, r = exp3(rng.normal(size=(n, 3))), exp3(rng.normal(size=(n, 3)) * 0.3)
    p_t, p = rng.normal(size=(n, 3)), rng.normal(size=(n, 3))
    e_p, e_p_norm, e_o, e_o_norm = frame_errors(p_t, r_t, p, r)
    np.testing.assert_array_equal(e_p, p_t - p)
    np.testing.assert_allclose(e_p_norm, np.linalg.norm(p_t - p, axis=1), rtol=1e-15)
    np.testing.assert_allclose(e_o, log3(r_t @ r.transpose(0, 2, 1)), rtol=0, atol=1e-14)
    np.testing.assert_allclose(exp3(e_o) @ r, r_t, rtol=0, atol=1e-12)
    np.testing.assert_allclose(e_o_norm, np.linalg.norm(e_o, axis=1), rtol=1e-15)
    one = frame_errors(p_t[7:8], r_t[7:8], p[7:8], r[7:8])
    whole = (e_p, e_p_norm, e_o, e_o_norm)
    assert all(np.array_equal(a[0], b[7]) for a, b in zip(one, whole, strict=True))


def test_the_kinematics_kernels_refuse_arrays_of_the_wrong_kind(boom):
    """Wrong shapes, dtypes, read-only outputs, bad indices: TypeError or ValueError, no crash."""
    from boomkit import _kernels

    kin = VectorKinematics(boom.model)
    n, nj = 2, kin.nj
    q = np.zeros((n, kin.nv))
    li, o = np.empty((n, nj, 4, 4)), np.empty((n, nj, 4, 4))
    args = [q, kin._column, kin._revolute, kin._axis, kin.placement0, kin._parents, li, o]
    _kernels.placements(*args)
    with pytest.raises(TypeError, match="float64"):
        _kernels.placements(q.astype(np.float32), *args[1:])
    with pytest.raises(TypeError, match="int64"):
        _kernels.placements(q, kin._column.astype(np.int32), *args[2:])
    with pytest.raises(ValueError, match="liMi: expected"):
        _kernels.placements(*args[:6], np.empty((n, nj, 4, 3)), o)
    with pytest.raises(ValueError, match="out of range"):
        _kernels.placements(q, kin._column + 100, *args[2:])
    frozen = np.empty((n, nj, 4, 4))
    frozen.flags.writeable = False
    with pytest.raises(TypeError, match="writable"):
        _kernels.placements(*args[:7], frozen)
    with pytest.raises(TypeError, match="C-contiguous"):
        _kernels.log3(np.zeros((4, 3, 3))[::2], np.empty((2, 3)))
    with pytest.raises(TypeError, match="8 arrays"):
        _kernels.placements(q)
    with pytest.raises(ValueError, match="expected"):
        _kernels.frame_errors(*[np.zeros((2, 3))] * 8)


def test_an_empty_batch_gives_empty_results(boom):
    """No poses: placements and statics of shape (0, …), not an error."""
    kin = VectorKinematics(boom.model)
    q = np.zeros((0, kin.nv))
    liMi, oMi = kin.placements(q)
    gravity, static, wrench = kin.statics(q, liMi, oMi, np.zeros((0, kin.nj, 6)))
    assert liMi.shape == oMi.shape == (0, kin.nj, 4, 4)
    assert gravity.shape == static.shape == (0, kin.nv) and wrench.shape == (0, kin.nj, 6)


@pytest.mark.parametrize("bad", [np.nan, np.inf, -np.inf])
def test_placements_checked_refuse_a_joint_value_that_is_not_finite(boom, bad):
    """Both backends, asked to check, refuse NaN and ±inf alike; unchecked, they compute."""
    from boomkit.errors import PoseError
    from boomkit.kinematics import NOT_FINITE, PinocchioKinematics, VectorKinematics

    q = np.tile(boom.mid_range_pose(), (3, 1))
    q[1, 2] = bad
    for kin in (VectorKinematics(boom.model), PinocchioKinematics(boom.model)):
        with pytest.raises(PoseError, match="finite numbers"):
            kin.placements(q, check=True)
        fine = kin.placements(q[[0, 2]], check=True)[1]
        np.testing.assert_array_equal(fine[0], fine[1])
    with pytest.raises(PoseError) as refused:
        VectorKinematics(boom.model).placements(q, check=True)
    assert str(refused.value) == NOT_FINITE
    # Unchecked, the finite poses are computed all the same (a solver's iterates).
    assert np.isfinite(VectorKinematics(boom.model).placements(q)[1][[0, 2]]).all()
