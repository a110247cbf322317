"""Loading URDFs, <beam> elements and side files."""

from __future__ import annotations

import math
import pickle

import numpy as np
import pytest

import boomkit
from boomkit.cli import main
from boomkit.errors import BeamPropertyError, FrameNotFound, LinkNotFound, SideFileError, URDFError


def test_bundled_boom_has_the_papers_links(boom):
    """The 24m-3R boom has a slewing joint and three links of the paper's lengths and masses."""
    assert boom.joint_names == ("slew", "j1", "j2", "j3")
    assert [f.name for f in boom.flex_links] == ["boom1", "boom2", "boom3"]
    np.testing.assert_allclose([f.length for f in boom.flex_links], [11.204, 7.8, 4.982])
    for f, area in zip(boom.flex_links, (0.0196, 0.012064, 0.006576), strict=True):
        assert f.mass == pytest.approx(7000 * area * f.length, rel=1e-6)
        assert f.spec.A == pytest.approx(area)
    np.testing.assert_allclose(np.degrees(boom.lower[1:]), [0, -180, -180])
    np.testing.assert_allclose(np.degrees(boom.upper[1:]), [90, 0, 40])
    assert boom.default_frame == "end_outlet"


def test_beam_frame_puts_luffing_deflection_in_the_boom_plane(boom):
    """Beam axis x runs along the link, z along the joint axis, y in the luffing plane."""
    for f in boom.flex_links:
        np.testing.assert_allclose(f.jRb, [[1, 0, 0], [0, 0, -1], [0, 1, 0]], atol=1e-15)


def test_ei_lateral_defaults_to_ei(write_urdf, cantilever_urdf):
    """EI_lateral is EI when absent; EA and GJ are rigid when absent."""
    boom = boomkit.load(write_urdf(cantilever_urdf('EI="3e5"')))
    spec = boom.flex_links[0].spec
    assert spec.EI_lateral == 3e5
    assert math.isinf(spec.EA) and math.isinf(spec.GJ) and spec.A is None


def test_side_file_overrides_and_adds_beams(write_urdf, cantilever_urdf, tmp_path):
    """A TOML side file adds beams to links and overrides the URDF's."""
    path = write_urdf(cantilever_urdf('EI="3e5"'))
    side = tmp_path / "b.toml"
    side.write_text('[arm]\nEI = 7e5\nEA = 1e9\ntip = "tip"\n')
    spec = boomkit.load(path, beams=side).flex_links[0].spec
    assert (spec.EI, spec.EA, spec.tip) == (7e5, 1e9, "tip")


def test_tip_attribute_sets_the_span(write_urdf, cantilever_urdf):
    """tip="FRAME" ends the span at that frame."""
    boom = boomkit.load(write_urdf(cantilever_urdf('EI="3e5" tip="tip"', length=2.5)))
    assert boom.flex_links[0].length == pytest.approx(2.5)
    assert boom.flex_links[0].tip_name == "tip"


@pytest.mark.parametrize(
    ("beam", "message"),
    [
        ('EI="-1"', "EI=-1 must be a positive number in N·m²"),
        ('EI="0"', "EI=0 must be a positive number"),
        ('EI="stiff"', "EI='stiff' is not a number"),
        ('EI="1e6" EA="nan"', "EA=nan must be a positive number in N"),
        ('EA="1e9"', "EI is missing"),
        (
            'EI="1e6" Ei="2"',
            "unknown key(s) Ei; valid keys are EI, EI_lateral, EA, GJ, A, W, W_lateral, f_y, "
            "side_area, tip",
        ),
    ],
)
def test_load_raises_if_beam_is_invalid(write_urdf, cantilever_urdf, beam, message):
    """Invalid <beam> attributes are refused with the link and the key named."""
    with pytest.raises(BeamPropertyError, match="link 'arm'") as err:
        boomkit.load(write_urdf(cantilever_urdf(beam)))
    assert message in str(err.value)


def test_load_raises_if_tip_frame_is_unknown(write_urdf, cantilever_urdf):
    """A tip naming no frame lists the frames that exist."""
    with pytest.raises(FrameNotFound, match="no frame named 'nowhere'.*tip"):
        boomkit.load(write_urdf(cantilever_urdf('EI="1e6" tip="nowhere"')))


def test_load_raises_if_beam_is_on_the_root_link(write_urdf):
    """A <beam> on the root link (no joint to bend from) is refused."""
    path = write_urdf('<link name="base"><beam EI="1e6"/></link>')
    with pytest.raises(BeamPropertyError, match="not moved by a joint"):
        boomkit.load(path)


def test_load_raises_if_last_link_has_no_tip(write_urdf):
    """A flexible link with no child joint and no tip attribute is refused, naming the fix."""
    body = """
  <link name="base"/>
  <joint name="j" type="revolute"><parent link="base"/><child link="arm"/>
    <axis xyz="0 1 0"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
  <link name="arm"><beam EI="1e6"/></link>"""
    with pytest.raises(BeamPropertyError, match='give tip="FRAME"'):
        boomkit.load(write_urdf(body))


def test_load_raises_if_file_is_missing(tmp_path):
    """A missing URDF is named."""
    with pytest.raises(URDFError, match="no such file"):
        boomkit.load(tmp_path / "nope.urdf")


def test_load_raises_if_xml_is_malformed(tmp_path):
    """Malformed XML is reported with its position."""
    path = tmp_path / "bad.urdf"
    path.write_text("<robot name='x'><link name='a'></robot>")
    with pytest.raises(URDFError, match=r"malformed XML \(mismatched tag: line 1"):
        boomkit.load(path)


def test_load_raises_if_side_file_names_unknown_link(boom, tmp_path):
    """A side-file table for a link that does not exist lists the links."""
    side = tmp_path / "b.toml"
    side.write_text("[boom9]\nEI = 1e6\n")
    with pytest.raises(LinkNotFound, match="no link named 'boom9'.*boom1, boom2, boom3"):
        boomkit.load(boom.urdf_path, beams=side)


def test_load_raises_if_side_file_is_not_toml(boom, tmp_path):
    """A side file that is not TOML is refused."""
    side = tmp_path / "b.toml"
    side.write_text("[boom1\nEI = 1e6\n")
    with pytest.raises(SideFileError, match="not valid TOML"):
        boomkit.load(boom.urdf_path, beams=side)


def test_example_robot_data_robots_load(ur5_urdf, robots_dir):
    """Third-party URDFs (UR5, and a Panda with prismatic fingers) load and evaluate."""
    panda = robots_dir / "panda_description" / "urdf" / "panda.urdf"
    for path in (ur5_urdf, panda):
        boom = boomkit.load(path)
        q = (np.clip(boom.lower, -1, 1) + np.clip(boom.upper, -1, 1)) / 2
        state = boom.pose(q)
        assert state.deviation == 0.0
        assert np.all(np.isfinite(state.gravity_torque))


@pytest.mark.parametrize(
    ("stations", "message"),
    [
        ('<station at="1.5" EI="1e6"/>', "'at' must be a fraction of the span from 0"),
        ('<station at="-0.1" EI="1e6"/>', "'at' must be a fraction of the span from 0"),
        ('<station EI="1e6"/>', "'at' must be a fraction of the span from 0"),
        ('<station at="0.5" EI="1e6"/><station at="0.5" EI="2e6"/>',
         "two <station> elements at 0.5"),
        ('<station at="0.5" Ei="1e6"/>', "<station> has unknown key(s) Ei; valid keys are at, EI"),
        ('<station at="0.5" EI="soft"/>', "EI='soft' is not a number"),
        ('<station at="0.5" A="-1"/>', "A=-1 must be a positive number"),
        ('<station at="0.5"/>', "gives no property"),
        ('<station at="0" EA="inf"/><station at="1" EA="1e9"/>', "both as inf (rigid) and as"),
    ],
)  # fmt: skip
def test_load_raises_if_a_station_is_invalid(write_urdf, cantilever_urdf, stations, message):
    """A bad <station> is refused in one line naming the link and what is wrong."""
    body = cantilever_urdf().replace('<beam EI="1e6"/>', f'<beam EI="1e6">{stations}</beam>')
    path = write_urdf(body)
    with pytest.raises(BeamPropertyError, match="link 'arm'") as err:
        boomkit.load(path)
    assert message in str(err.value) and "\n" not in str(err.value), str(err.value)
    assert main(["info", str(path)]) == 2


def test_a_cylinder_base_on_a_bracket_is_read_in_its_joint_frame(write_urdf):
    """parent_xyz is in the parent link's frame, which a fixed joint may move off the joint."""
    body = """
  <link name="base"/>
  <joint name="j1" type="revolute"><parent link="base"/><child link="arm"/>
    <origin xyz="0 0 0"/><axis xyz="0 -1 0"/>
    <limit lower="-1.5" upper="1.5" effort="1" velocity="1"/></joint>
  <link name="arm"><beam EI="1e8"/>
    <inertial><origin xyz="4 0 0"/><mass value="100"/>
      <inertia ixx="1" ixy="0" ixz="0" iyy="1" iyz="0" izz="1"/></inertial></link>
  <joint name="bracket_joint" type="fixed"><parent link="arm"/><child link="bracket"/>
    <origin xyz="3 0 0.3"/></joint>
  <link name="bracket"/>
  <joint name="j2" type="revolute"><parent link="bracket"/><child link="fly"/>
    <origin xyz="5 0 -0.3"/><axis xyz="0 -1 0"/>
    <limit lower="-1.5" upper="1.5" effort="1" velocity="1"/></joint>
  <link name="fly"><beam EI="1e8"/>
    <inertial><origin xyz="2 0 0"/><mass value="50"/>
      <inertia ixx="1" ixy="0" ixz="0" iyy="1" iyz="0" izz="1"/></inertial></link>
  <joint name="tip_joint" type="fixed"><parent link="fly"/><child link="tip"/>
    <origin xyz="4 0 0"/></joint>
  <link name="tip"/>
  <cylinder joint="j2" parent_xyz="1 0 0.5" child_xyz="-0.5 0 0.4" stiffness="3e7"/>
  <compliance joint="j1" k="2e8"/>
"""
    boom = boomkit.load(write_urdf(body))
    (cyl,) = boom.boom_model.cylinders
    (comp,) = boom.boom_model.compliances
    assert cyl.parent_joint == boom.model.getJointId("j1")
    assert np.allclose(cyl.parent_point, [4.0, 0.0, 0.8])  # bracket origin + point
    assert np.allclose(cyl.child_point, [-0.5, 0.0, 0.4]) and cyl.stiffness == 3e7
    assert (comp.joint, comp.k) == ("j1", 2e8)


def test_a_station_profile_is_read_once_and_cannot_be_changed():
    """BeamSpec.profile gives the stations' values, the same read-only arrays every time."""
    from dataclasses import replace

    from boomkit.model import BeamSpec, Station

    stations = (Station(0.0, (("W", 2e-3), ("EI", 5e8))), Station(1.0, (("W", 1e-3),)))
    spec = BeamSpec(EI=4e8, EI_lateral=4e8, stations=stations)
    at, values = spec.profile("W")
    assert at.tolist() == [0.0, 1.0] and values.tolist() == [2e-3, 1e-3]
    again = spec.profile("W")
    assert again[0] is at and again[1] is values
    with pytest.raises(ValueError):
        values[0] = 0.0
    assert spec.profile("EI")[1].tolist() == [5e8]
    assert spec.profile("A") is None
    other = replace(spec, stations=(Station(0.5, (("W", 7e-3),)),))
    assert other.profile("W")[1].tolist() == [7e-3]
    assert spec.profile("W")[1].tolist() == [2e-3, 1e-3]
    assert other == replace(other) and hash(spec) == hash(replace(spec))
    copy = pickle.loads(pickle.dumps(spec))
    assert copy == spec and "_profiles" not in copy.__dict__
    assert copy.profile("W")[1].tolist() == [2e-3, 1e-3]
