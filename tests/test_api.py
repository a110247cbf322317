"""The public API: the names of ``boomkit``, a light import, Boom's own checks."""

from __future__ import annotations

import subprocess
import sys
import warnings
from pathlib import Path

import numpy as np
import pytest

import boomkit
from boomkit import targets

ROOT = Path(__file__).resolve().parents[1]
Q = np.radians([0.0, 37.0, -5.0, 35.0])


def test_every_public_name_resolves_and_dir_lists_it():
    """Each name of __all__ loads, is listed by dir(boomkit), and has one home."""
    assert len(set(boomkit.__all__)) == len(boomkit.__all__)
    assert set(boomkit.__all__) == set(boomkit._HOMES)
    assert set(boomkit.__all__) <= set(dir(boomkit))
    for name in boomkit.__all__:
        assert getattr(boomkit, name) is not None, name


def test_the_names_a_user_needs_are_there():
    """Loading, results, compensation, calibration, URDFs, sensors and errors are exported."""
    wanted = {
        "load", "Boom", "Load", "compensate", "Compensation", "PoseState", "LinkDeflection",
        "BatchState", "Reach", "Trajectory", "StudyArrays", "Calibration", "calibrate",
        "make_urdf", "Inclinometers", "BoomkitError", "NotABoomModel", "PoseError",
    }  # fmt: skip
    assert wanted <= set(boomkit.__all__)
    from boomkit.calibration import calibrate
    from boomkit.generator import write_urdf

    assert boomkit.calibrate is calibrate and boomkit.make_urdf is write_urdf


def test_every_exported_error_derives_from_boomkit_error():
    """The exported exceptions are BoomkitErrors."""
    for name in boomkit.__all__:
        value = getattr(boomkit, name)
        if isinstance(value, type) and issubclass(value, Exception):
            assert issubclass(value, boomkit.BoomkitError), name


def test_import_boomkit_stays_light():
    """``import boomkit`` loads neither numpy nor Pinocchio (the command starts fast)."""
    code = (
        "import sys, boomkit; dir(boomkit); "
        "print(sorted({'numpy', 'pinocchio'} & set(sys.modules)))"
    )
    out = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, check=True, cwd=ROOT
    )
    assert out.stdout.strip() == "[]"


@pytest.mark.parametrize("given", ["boom.urdf", Path("urdf/boom.urdf")])
def test_boom_given_a_path_says_to_use_load(given):
    """Boom(path) says, in one line, to use boomkit.load(path)."""
    with pytest.raises(boomkit.NotABoomModel) as info:
        boomkit.Boom(given)
    message = str(info.value)
    assert "\n" not in message and f"boomkit.load({str(given)!r})" in message


@pytest.mark.parametrize("given", [object(), None])
def test_boom_given_something_else_names_the_argument(given):
    """Boom(object()) and Boom(None) are BoomkitErrors naming boom_model and its type."""
    with pytest.raises(boomkit.BoomkitError, match=f"boom_model={type(given).__name__}"):
        boomkit.Boom(given)


def test_boom_compensate_is_compensate(boom):
    """Boom.compensate gives boomkit.compensate's answer."""
    load = boomkit.Load(density=9000, payload=200.0)
    mine = boom.compensate(Q, "paper", load=load, theory="second-order")
    theirs = boomkit.compensate(boom, Q, "paper", load=load, theory="second-order")
    assert mine.method == "paper" and mine.theory == "second-order"
    np.testing.assert_array_equal(mine.q_command, theirs.q_command)


def test_path_returns_a_trajectory_and_the_old_name_warns(boom):
    """Boom.path returns a Trajectory; targets.Path still names it, with a warning."""
    result = boom.path([[15, -3, 8], [15, 3, 8]], step=1.0)
    assert isinstance(result, boomkit.Trajectory)
    with pytest.warns(DeprecationWarning, match="boomkit.Trajectory"):
        assert targets.Path is boomkit.Trajectory
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        assert targets.Trajectory is boomkit.Trajectory
