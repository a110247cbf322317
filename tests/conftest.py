"""Shared fixtures: the bundled boom (loaded once), third-party URDFs, inline URDFs."""

from __future__ import annotations

import importlib.metadata
import signal
from collections.abc import Callable
from pathlib import Path

import pytest
from hypothesis import settings

import boomkit

# Property-based tests draw the same examples on every run (a seed per test, no database
# of past failures): a run on a fresh clone fails exactly where the last one did, never on
# an example a random draw happened to find. An example found worth keeping goes into
# its test with @example.
settings.register_profile("boomkit", derandomize=True, database=None)
settings.load_profile("boomkit")


def pytest_configure(config: pytest.Config) -> None:
    """Deliver the signals the tests send as at a terminal, however the suite started.

    A shell without job control starts a background command (`cmd &` in a script, a CI
    runner's step) with SIGINT ignored, `nohup` with SIGHUP ignored, and an ignored
    signal stays ignored in every process started from there: boomkit honours that, as
    Unix programs do, so the Ctrl-C and hang-up tests would see their signals vanish.
    The tests stand for a user at a terminal: Python's own Ctrl-C handler (a handler,
    unlike "ignore", is reset at exec) and the default hang-up and termination are put
    back.
    """
    if signal.getsignal(signal.SIGINT) is signal.SIG_IGN:
        signal.signal(signal.SIGINT, signal.default_int_handler)
    for number in (signal.SIGHUP, signal.SIGTERM):
        if signal.getsignal(number) is signal.SIG_IGN:
            signal.signal(number, signal.SIG_DFL)


ROOT = Path(__file__).resolve().parents[1]
BOOM_URDF = ROOT / "urdf" / "boom_24m_3r.urdf"
DATA = Path(__file__).resolve().parent / "data"


def example_robot_data_dir() -> Path:
    """The robots folder that the example-robot-data wheel installs (no Python module)."""
    dist = importlib.metadata.distribution("example-robot-data")
    return Path(str(dist.locate_file("cmeel.prefix/share/example-robot-data/robots")))


@pytest.fixture(scope="session")
def boom() -> boomkit.Boom:
    """The bundled 24m-3R boom."""
    return boomkit.load(BOOM_URDF)


@pytest.fixture(scope="session")
def ur5_urdf() -> Path:
    """The UR5 URDF of example-robot-data."""
    path = example_robot_data_dir() / "ur_description" / "urdf" / "ur5_robot.urdf"
    assert path.is_file(), f"example-robot-data is not installed where expected: {path}"
    return path


@pytest.fixture(scope="session")
def robots_dir() -> Path:
    """The example-robot-data robots folder."""
    return example_robot_data_dir()


@pytest.fixture(scope="session")
def ur5_beams() -> Path:
    """A side file of made-up beam properties for two UR5 links."""
    return DATA / "ur5_beams.toml"


@pytest.fixture
def write_urdf(tmp_path: Path) -> Callable[[str], Path]:
    """Write an inline URDF body (the part inside <robot>) to a file and return its path."""

    def _write(body: str, name: str = "robot.urdf") -> Path:
        path = tmp_path / name
        path.write_text(f'<?xml version="1.0"?>\n<robot name="t">\n{body}\n</robot>\n')
        return path

    return _write


@pytest.fixture
def cantilever_urdf() -> Callable[..., str]:
    """Factory of inline URDF bodies with one flexible link (see ``_cantilever_urdf``)."""
    return _cantilever_urdf


@pytest.fixture
def slewing_arm_urdf() -> Callable[..., str]:
    """Factory of inline URDF bodies: slew, luff, telescope (see ``_slewing_arm_urdf``)."""
    return _slewing_arm_urdf


def _slewing_arm_urdf(luff_axis: str = "0 -1 0", extend_axis: str = "1 0 0") -> str:
    """A turret slewing about z, an arm luffing, a tube it extends (prismatic).

    The arm turns about ``luff_axis``, the tube slides along ``extend_axis``; every link
    has a mass off its joint.
    """
    return f"""
  <link name="base"/>
  <joint name="slew" type="revolute">
    <parent link="base"/><child link="turret"/><axis xyz="0 0 1"/>
    <limit lower="-3" upper="3" effort="1" velocity="1"/>
  </joint>
  <link name="turret">
    <inertial><mass value="50"/><inertia ixx="1" ixy="0" ixz="0" iyy="1" iyz="0" izz="1"/>
    </inertial>
  </link>
  <joint name="luff" type="revolute">
    <parent link="turret"/><child link="arm"/><origin xyz="0.2 0 1"/><axis xyz="{luff_axis}"/>
    <limit lower="-1.5" upper="1.5" effort="1" velocity="1"/>
  </joint>
  <link name="arm">
    <inertial><origin xyz="1.7 0 0"/><mass value="120"/>
      <inertia ixx="1" ixy="0" ixz="0" iyy="1" iyz="0" izz="1"/></inertial>
  </link>
  <joint name="ext" type="prismatic">
    <parent link="arm"/><child link="tele"/><origin xyz="3 0 0"/><axis xyz="{extend_axis}"/>
    <limit lower="0" upper="2" effort="1" velocity="1"/>
  </joint>
  <link name="tele">
    <inertial><origin xyz="0.5 0 0"/><mass value="80"/>
      <inertia ixx="1" ixy="0" ixz="0" iyy="1" iyz="0" izz="1"/></inertial>
  </link>
"""


def _cantilever_urdf(
    beam: str = 'EI="1e6"',
    mass: float = 10.0,
    length: float = 2.0,
    com: float | None = None,
    stations: str = "",
) -> str:
    """One horizontal link of ``length`` on a joint about −y, with a tip frame.

    Its centre of mass at ``com`` along the span (mid-span when ``None``); ``stations``
    are the ``<beam>``'s children.
    """
    centre = length / 2 if com is None else com
    element = f"<beam {beam}>{stations}</beam>" if stations else f"<beam {beam}/>"
    return f"""
  <link name="base"/>
  <joint name="j" type="revolute">
    <parent link="base"/><child link="arm"/>
    <origin xyz="0 0 0"/><axis xyz="0 -1 0"/>
    <limit lower="-1.5" upper="1.5" effort="1" velocity="1"/>
  </joint>
  <link name="arm">
    <inertial><origin xyz="{centre!r} 0 0"/><mass value="{mass}"/>
      <inertia ixx="1" ixy="0" ixz="0" iyy="1" iyz="0" izz="1"/></inertial>
    {element}
  </link>
  <joint name="tip_joint" type="fixed">
    <parent link="arm"/><child link="tip"/><origin xyz="{length} 0 0"/>
  </joint>
  <link name="tip"/>
"""
