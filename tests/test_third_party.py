"""URDFs nobody wrote for boomkit: telescopic joints, branched trees, example-robot-data robots."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

import boomkit

G = 9.81  # [m/s²]

TELESCOPIC = """
  <link name="base"/>
  <joint name="luff" type="revolute">
    <parent link="base"/><child link="outer"/><axis xyz="0 -1 0"/>
    <limit lower="-1" upper="1.5" effort="1" velocity="1"/>
  </joint>
  <link name="outer"><beam EI="4e5"/></link>
  <joint name="extend" type="prismatic">
    <parent link="outer"/><child link="inner"/><origin xyz="1.5 0 0"/><axis xyz="1 0 0"/>
    <limit lower="0" upper="2" effort="1" velocity="1"/>
  </joint>
  <link name="inner">
    <inertial><origin xyz="1.0 0 0"/><mass value="30"/>
      <inertia ixx="1" ixy="0" ixz="0" iyy="1" iyz="0" izz="1"/></inertial>
  </link>
  <joint name="tip_joint" type="fixed">
    <parent link="inner"/><child link="tip"/><origin xyz="2.0 0 0"/>
  </joint>
  <link name="tip"/>
"""


@pytest.mark.parametrize("extension", [0.0, 1.0])
def test_telescopic_span_follows_the_prismatic_joint(write_urdf, extension):
    """The outer tube's span runs to the inner tube's current origin: hand-calculated sag."""
    boom = boomkit.load(write_urdf(TELESCOPIC))
    state = boom.pose([0.0, extension])
    span = 1.5 + extension
    assert state.links[0].length == pytest.approx(span)
    p, m, ei = 30 * G, 30 * G * 1.0, 4e5  # the inner tube's weight, and its moment at the tip
    v = p * span**3 / (3 * ei) + m * span**2 / (2 * ei)
    theta = p * span**2 / (2 * ei) + m * span / ei
    assert state.deviation_vector[2] == pytest.approx(-(v + 2.0 * theta), rel=1e-4)


BRANCHED = """
  <link name="base"/>
  <joint name="root" type="revolute">
    <parent link="base"/><child link="trunk"/><axis xyz="0 -1 0"/>
    <limit lower="-1" upper="1" effort="1" velocity="1"/>
  </joint>
  <link name="trunk"><beam EI="2e5"/></link>
  <joint name="near" type="revolute">
    <parent link="trunk"/><child link="left"/><origin xyz="1.0 0 0"/><axis xyz="0 -1 0"/>
    <limit lower="-1" upper="1" effort="1" velocity="1"/>
  </joint>
  <link name="left">
    <inertial><origin xyz="0.5 0 0"/><mass value="20"/>
      <inertia ixx="1" ixy="0" ixz="0" iyy="1" iyz="0" izz="1"/></inertial>
  </link>
  <joint name="far" type="revolute">
    <parent link="trunk"/><child link="right"/><origin xyz="2.0 0 0"/><axis xyz="0 -1 0"/>
    <limit lower="-1" upper="1" effort="1" velocity="1"/>
  </joint>
  <link name="right">
    <inertial><origin xyz="0.3 0 0"/><mass value="12"/>
      <inertia ixx="1" ixy="0" ixz="0" iyy="1" iyz="0" izz="1"/></inertial>
  </link>
"""


def test_branched_trunk_sums_the_loads_of_both_branches(write_urdf):
    """A trunk carrying two branches sags by the superposed point force and moment cases."""
    boom = boomkit.load(write_urdf(BRANCHED))
    state = boom.pose(np.zeros(3))
    trunk = state.link("trunk")
    L, ei = 2.0, 2e5
    assert trunk.length == pytest.approx(L)  # to the farther child
    sag = 0.0
    for mass, a, lever in ((20, 1.0, 0.5), (12, 2.0, 0.3)):
        p, m = mass * G, mass * G * lever
        sag += p * a * a * (3 * L - a) / (6 * ei) + m * a * (2 * L - a) / (2 * ei)
    assert trunk.elastic_tip_displacement[2] == pytest.approx(-sag, rel=1e-12)
    model = pin.buildModelFromUrdf(str(boom.urdf_path))
    expected = pin.computeGeneralizedGravity(model, model.createData(), np.zeros(3))
    np.testing.assert_allclose(state.gravity_torque, expected, rtol=1e-12)


ROBOTS = [
    # (URDF under example-robot-data's robots/, side file, endpoint frame, poses [rad])
    (
        "ur_description/urdf/ur5_robot.urdf",
        "ur5_fe.toml",
        "tool0",
        [[0.3, -1.0, 1.2, -0.5, 1.0, 0.2], [-1.0, -0.3, 0.4, 0.8, -0.6, 0.0]],
    ),
    (
        "panda_description/urdf/panda.urdf",
        "panda_fe.toml",
        "panda_hand_tcp",
        [[0.3, -0.5, 0.2, -1.5, 0.1, 1.2, 0.3, 0.01, 0.01], [0, 0.8, 0, -1.0, 0, 1.5, 0, 0, 0]],
    ),
    (
        "solo_description/robots/solo12.urdf",
        "solo12_fe.toml",
        "FL_FOOT",
        [[0.1, 0.8, -1.6, 0, 0.8, -1.6, 0, -0.8, 1.6, -0.1, -0.8, 1.6], [0.0] * 12],
    ),
    (
        "a1_description/urdf/a1.urdf",
        "a1_fe.toml",
        "FR_foot",
        [[0.1, 0.8, -1.6] * 4, [0.0] * 12, [0, 0, 0, -0.3, 1.2, -2.0, 0, 0, 0, 0, 0, 0]],
    ),
]


@pytest.mark.parametrize(("urdf", "beams", "frame", "poses"), ROBOTS)
def test_example_robot_data_robot_matches_pinocchio_and_fe(robots_dir, urdf, beams, frame, poses):
    """Third-party robots with a side file: Pinocchio's g(q), and an FE frame model's deflection."""
    from conftest import DATA
    from fe_model import fe_tree_displacement

    boom = boomkit.load(robots_dir / urdf, beams=DATA / beams)
    model = pin.buildModelFromUrdf(str(robots_dir / urdf))
    data = model.createData()
    for q in np.array(poses):
        state = boom.pose(q, frame=frame, allow_outside_limits=True)
        np.testing.assert_allclose(
            state.gravity_torque, pin.computeGeneralizedGravity(model, data, q), atol=1e-9
        )
        fe = fe_tree_displacement(boom, q, frame=frame)
        assert np.linalg.norm(fe) > 1e-7
        assert np.linalg.norm(state.deviation_vector - fe) < 0.01 * np.linalg.norm(fe)


def test_batch_follows_the_telescopic_span(write_urdf):
    """The vectorised engine gives the per-pose results of a telescopic boom."""
    boom = boomkit.load(write_urdf(TELESCOPIC))
    q = np.array([[0.2, 0.0], [0.1, 0.7], [-0.3, 1.9]])
    state = boom.engine().evaluate(q)
    for k, qk in enumerate(q):
        np.testing.assert_allclose(
            state.endpoint_deflected[k], boom.pose(qk).endpoint_deflected, atol=1e-12
        )
