"""The single-pose path (issue 20): the engine's own results built unchecked, and cheaper.

The engine builds its states without the constructors' shape checks (they are for
results a user builds); these tests hold that those states would pass the checks, and
that the shortcuts of the one-pose path give the numbers of the general path.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pinocchio as pin
import pytest
from conftest import ROOT

import boomkit
from boomkit.kinematics import VectorKinematics, cross3, lengths
from boomkit.states import BatchState, LinkDeflection, PoseState
from boomkit.statics import LinkLoads, euler_ratios

BOOMS = ["boom_24m_3r", "boom_36m_4r", "boom_52m_5rz"]


def _fields(obj: object) -> dict[str, object]:
    return {f.name: getattr(obj, f.name) for f in dataclasses.fields(obj)}  # type: ignore[arg-type]


def _poses(boom: boomkit.Boom, n: int, seed: int) -> np.ndarray:
    rng = np.random.default_rng(seed)
    return rng.uniform(
        np.maximum(boom.lower, -np.pi), np.minimum(boom.upper, np.pi), (n, boom.lower.size)
    )


@pytest.fixture(scope="module", params=BOOMS)
def bundled(request: pytest.FixtureRequest) -> boomkit.Boom:
    return boomkit.load(ROOT / "urdf" / f"{request.param}.urdf")


@pytest.mark.parametrize("backend", ["vector", "pinocchio"])
@pytest.mark.parametrize("all_frames", [False, True])
def test_engine_states_pass_the_checked_constructor(bundled, backend, all_frames):
    """What the engine builds unchecked, BatchState's own checks accept, unchanged."""
    q = _poses(bundled, 3, seed=1)
    state = bundled.engine(boomkit.Load(payload=150), None, backend).evaluate(
        q, all_frames=all_frames
    )
    checked = BatchState(**_fields(state))
    for name, value in _fields(state).items():
        again = getattr(checked, name)
        if isinstance(value, np.ndarray):
            np.testing.assert_array_equal(again, value)
        else:
            assert again is value or again == value


def test_pose_states_pass_the_checked_constructors(bundled):
    """Boom.pose's PoseState and LinkDeflections pass the checks a user's would."""
    state = bundled.pose(bundled.mid_range_pose(), load=boomkit.Load(line_mass=20))
    PoseState(**_fields(state))
    for link in state.links:
        LinkDeflection(**_fields(link))


def test_pose_link_tips_are_the_placements_of_the_span_ends(bundled):
    """Each link's tips are its joint's placements applied to the span end (bent: plus u)."""
    state = bundled.pose(bundled.mid_range_pose(), load=boomkit.Load(payload=200))
    flex = {f.name: f for f in bundled.flex_links}
    for item in state.links:
        link = flex[item.name]
        end = link.axis * item.length
        rigid, bent = state.oMi_rigid[item.joint_id], state.oMi_deflected[item.joint_id]
        np.testing.assert_allclose(item.tip_rigid, rigid[:3, :3] @ end + rigid[:3, 3], rtol=1e-14)
        tip_u = np.linalg.solve(rigid[:3, :3], item.elastic_tip_displacement)
        expected = bent[:3, :3] @ (end + tip_u) + bent[:3, 3]
        np.testing.assert_allclose(item.tip_deflected, expected, rtol=1e-12, atol=1e-12)


def test_one_pose_equals_its_batch(bundled):
    """A pose evaluated alone gives what it gives among others (to 1e-12)."""
    q = _poses(bundled, 6, seed=4)
    engine = bundled.engine(boomkit.Load(payload=100))
    batch = engine.evaluate(q, all_frames=True)
    for i in range(q.shape[0]):
        one = engine.evaluate(q[i : i + 1], all_frames=True)
        for name in ("endpoint_deflected", "oMf_deflected", "tip_displacement", "euler_ratio"):
            a, b = getattr(one, name)[0], getattr(batch, name)[i]
            scale = max(float(np.abs(b).max()), 1e-300)
            assert np.abs(a - b).max() <= 1e-12 * scale, name


def test_iterates_may_leave_out_the_euler_ratios(bundled):
    """``ratios=False`` changes nothing but the Euler ratios, which are then unknown."""
    q = _poses(bundled, 4, seed=2)
    engine = bundled.engine(None, None, "vector")
    full = engine.evaluate(q)
    lean = engine.evaluate(q, ratios=False)
    assert lean.euler_ratio is None
    np.testing.assert_array_equal(full.euler_ratio, euler_ratios(engine.tables, full.loads))
    for name, value in _fields(full).items():
        if isinstance(value, np.ndarray) and name != "euler_ratio":
            np.testing.assert_array_equal(getattr(lean, name), value)


def test_packed_loads_give_the_responses_of_unpacked_ones(bundled):
    """A tabulated link's packed row is its loads: responses without it are the same."""
    q = _poses(bundled, 3, seed=3)
    engine = bundled.engine(boomkit.Load(payload=80, line_mass=10))
    state = engine.evaluate(q)
    loads = state.loads
    packed = [ld.__dict__.get("_packed") is not None for ld in loads]
    assert any(packed)  # the bundled booms' links have fixed geometry
    plain = [ld.select(np.arange(q.shape[0])) for ld in loads]
    assert all(ld.__dict__.get("_packed") is None for ld in plain)
    liMi, _ = engine.kinematics.placements(q)
    tables = engine.tables
    points = [ld.positions.shape[1] - t.inputs.drives for ld, t in zip(loads, tables, strict=True)]
    a = engine.responses(loads, points, state.spans, liMi, (), None)
    b = engine.responses(plain, points, state.spans, liMi, (), None)
    for ra, rb in zip(a, b, strict=True):
        for x, y in zip(ra, rb, strict=True):
            np.testing.assert_array_equal(x, y)


def test_link_loads_trusted_is_the_checked_constructor():
    """LinkLoads.trusted holds what the constructor would, given every field."""
    rng = np.random.default_rng(0)
    n, k = 2, 3
    fields = {
        "length": np.full(n, 4.0),
        "q_root": rng.normal(size=(n, 3)),
        "q_tip": rng.normal(size=(n, 3)),
        "forces": rng.normal(size=(n, k, 3)),
        "moments": rng.normal(size=(n, k, 3)),
        "positions": rng.uniform(0, 4, (n, k)),
        "ramps": np.zeros((n, 0, 3)),
        "ramp_positions": np.zeros((n, 0)),
    }
    assert LinkLoads.trusted(**fields) == LinkLoads(**fields)


def test_cross3_is_numpys():
    """cross3 is np.cross exactly."""
    rng = np.random.default_rng(5)
    a, b = rng.normal(size=(7, 4, 3)), rng.normal(size=(4, 3))
    np.testing.assert_array_equal(cross3(a, b), np.cross(a, b))


def test_lengths_are_numpys_norms_bit_for_bit():
    """lengths() is np.linalg.norm along an axis, the same numbers exactly."""
    rng = np.random.default_rng(6)
    for scale in (1e-9, 1.0, 1e6):
        v = rng.normal(size=(50, 4, 3)) * scale
        np.testing.assert_array_equal(lengths(v, 2), np.linalg.norm(v, axis=2))
        np.testing.assert_array_equal(lengths(v[:, 0], 1), np.linalg.norm(v[:, 0], axis=1))


def test_vector_placements_with_prismatic_joints_are_pinocchios():
    """Every joint's motion at once: revolute, prismatic and unaligned axes, as Pinocchio."""
    model = pin.Model()
    rng = np.random.default_rng(0)
    parent = 0
    axis = np.array([0.3, 0.4, 0.866]) / np.linalg.norm([0.3, 0.4, 0.866])
    joints = [
        pin.JointModelRZ(),
        pin.JointModelPX(),
        pin.JointModelRY(),
        pin.JointModelPZ(),
        pin.JointModelRevoluteUnaligned(axis),
    ]
    for i, joint in enumerate(joints):
        place = pin.SE3(pin.exp3(rng.normal(size=3)), rng.normal(size=3))
        parent = model.addJoint(parent, joint, place, f"j{i}")
        model.appendBodyToJoint(parent, pin.Inertia.Random(), pin.SE3.Identity())
    q = rng.normal(size=(9, model.nv))
    liMi, oMi = VectorKinematics(model).placements(q)
    data = model.createData()
    for k in range(q.shape[0]):
        pin.forwardKinematics(model, data, q[k])
        for i in range(1, model.njoints):
            np.testing.assert_allclose(oMi[k, i], data.oMi[i].homogeneous, atol=1e-12)
            np.testing.assert_allclose(liMi[k, i], data.liMi[i].homogeneous, atol=1e-12)
