"""The public API: the names of ``boomkit``, a light import, Boom's own checks."""

from __future__ import annotations

import subprocess
import sys
import warnings
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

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


# -- every public entry point checks its arguments -----------------------------------
BOOM_PATH = str(ROOT / "urdf" / "boom_24m_3r.urdf")
POSES = np.radians([[0.0, 37.0, -5.0, 35.0], [0.0, 53.0, -73.0, -49.0]])


def _state(boom):
    return boom.pose(Q)


#: (call on the boom, the argument the refusal names).
BAD_CALLS = {
    "load(None)": (lambda b: boomkit.load(None), "path"),
    "load(123)": (lambda b: boomkit.load(123), "path"),
    "load(bytes)": (lambda b: boomkit.load(BOOM_PATH.encode()), "path"),
    "load(beams=123)": (lambda b: boomkit.load(BOOM_PATH, beams=123), "beams"),
    "Boom(object())": (lambda b: boomkit.Boom(object()), "boom_model"),
    "Boom(None)": (lambda b: boomkit.Boom(None), "boom_model"),
    "pose load=str": (lambda b: b.pose(Q, load="heavy"), "load"),
    "pose frame=1": (lambda b: b.pose(Q, frame=1), "frame"),
    "pose theory=1": (lambda b: b.pose(Q, theory=1), "theory"),
    "pose allow=str": (lambda b: b.pose(Q, allow_outside_limits="yes"), "allow_outside_limits"),
    "study client=object": (lambda b: b.study(POSES, client=object()), "client"),
    "study chunk=0": (lambda b: b.study(POSES, chunk=0), "chunk"),
    "study chunk=-1": (lambda b: b.study(POSES, chunk=-1), "chunk"),
    "study chunk=2.5": (lambda b: b.study(POSES, chunk=2.5), "chunk"),
    "study chunk=True": (lambda b: b.study(POSES, chunk=True), "chunk"),
    "study methods=str": (lambda b: b.study(POSES, methods="exact"), "methods"),
    "study load=dict": (lambda b: b.study(POSES, load={"payload": 2}), "load"),
    "study fractions=str": (lambda b: b.study(POSES, sensor_fractions="x"), "sensor_fractions"),
    "engine backend": (lambda b: b.engine(backend="gpu"), "backend"),
    "reach load=str": (lambda b: b.reach([15, 0, 8], load="heavy"), "load"),
    "path step=str": (lambda b: b.path([[15, 0, 8], [15, 1, 8]], step="x"), "step"),
    "path max_joint_step": (
        lambda b: b.path([[15, 0, 8], [15, 1, 8]], max_joint_step=None),
        "max_joint_step",
    ),
    "section_frames state": (lambda b: b.section_frames(None, "boom1", 1.0), "state"),
    "section_frames link": (lambda b: b.section_frames(_state(b), "turret", 1.0), "link"),
    "centreline x": (lambda b: b.centreline(_state(b), "boom1", "x"), "x"),
    "compensate boom": (lambda b: boomkit.compensate(None, Q), "boom"),
    "compensate load": (lambda b: boomkit.compensate(b, Q, load=3), "load"),
    "compensate source": (lambda b: boomkit.compensate(b, Q, source=object()), "source"),
    "Readings NaN": (
        lambda b: boomkit.Readings(q=POSES, fractions=(1.0,), gamma=np.full((2, 3, 1), np.nan)),
        "gamma",
    ),
    "Readings shape": (
        lambda b: boomkit.Readings(q=POSES, fractions=(1.0,), gamma=np.zeros((2, 3))),
        "gamma",
    ),
    "Readings q": (
        lambda b: boomkit.Readings(q="q", fractions=(1.0,), gamma=np.zeros((2, 3, 1))),
        "q",
    ),
    "Readings fractions": (
        lambda b: boomkit.Readings(q=POSES, fractions=None, gamma=np.zeros((2, 3, 1))),
        "fractions",
    ),
    "Measurements shape": (
        lambda b: boomkit.Measurements(q=POSES, deviation=np.zeros((3, 3))),
        "deviation",
    ),
    "Measurements NaN": (
        lambda b: boomkit.Measurements(q=POSES * np.nan, deviation=np.zeros((2, 3))),
        "q",
    ),
    "calibrate boom": (lambda b: boomkit.calibrate(None, None), "boom"),
    "calibrate measurements": (lambda b: boomkit.calibrate(b, "m.csv"), "measurements"),
    "calibrate joints": (
        lambda b: boomkit.calibrate(
            b, boomkit.Measurements(q=np.zeros((2, 3)), deviation=np.zeros((2, 3)))
        ),
        "measurements",
    ),
    "calibrate sigma": (
        lambda b: boomkit.calibrate(
            b, boomkit.Measurements(q=POSES, deviation=np.zeros((2, 3))), position_sigma="1"
        ),
        "position_sigma",
    ),
    "read_measurements path": (lambda b: boomkit.read_measurements(None, b), "path"),
    "read_readings boom": (lambda b: boomkit.read_readings(BOOM_PATH, "boom", (1.0,)), "boom"),
    "Inclinometers fractions": (lambda b: boomkit.Inclinometers(fractions="x"), "fractions"),
    "Inclinometers noise": (lambda b: boomkit.Inclinometers(noise_deg="x"), "noise_deg"),
    "build_scene state": (lambda b: boomkit.build_scene(b, None, b.compensate(Q)), "state"),
    "build_scene exaggeration": (
        lambda b: boomkit.build_scene(b, _state(b), b.compensate(Q), exaggeration="x"),
        "exaggeration",
    ),
    "make_urdf spec": (lambda b: boomkit.make_urdf({"name": "x"}, "x.urdf"), "spec"),
    "read_spec path": (lambda b: boomkit.read_spec(3), "path"),
    "register_theory": (lambda b: boomkit.register_theory(None), "cls"),
}


@pytest.mark.parametrize("case", list(BAD_CALLS))
def test_a_bad_argument_is_a_boomkit_error_naming_it(boom, case):
    """Each bad argument: an ArgumentError (a TypeError and a ValueError too) naming it."""
    call, argument = BAD_CALLS[case]
    with pytest.raises(boomkit.BoomkitError) as info:
        call(boom)
    message = str(info.value)
    assert "\n" not in message and f"{argument}=" in message, message
    assert isinstance(info.value, TypeError | ValueError)
    if isinstance(info.value, boomkit.ArgumentError):
        assert info.value.argument == argument
        assert isinstance(info.value, TypeError) and isinstance(info.value, ValueError)


def test_a_study_of_no_pose_is_an_empty_result(boom):
    """`study(np.zeros((0, nv)))`: every array with no row, each method's too."""
    arrays, comps = boom.study(
        np.zeros((0, 4)), methods=("exact", "paper"), sensor_fractions=(1.0,)
    )
    whole, _ = boom.study(POSES[:1], methods=("exact", "paper"), sensor_fractions=(1.0,))
    for name in arrays.__dataclass_fields__:
        value, full = getattr(arrays, name), getattr(whole, name)
        if isinstance(value, np.ndarray):
            assert value.shape == (0, *full.shape[1:]), name
    assert set(comps) == {"exact", "paper"} and comps["exact"].q_command.shape == (0, 4)


def test_argument_errors_pickle_whole():
    """An ArgumentError comes back from a worker with its message and argument."""
    import pickle

    error = boomkit.ArgumentError("chunk", object(), "a whole number ≥ 1", "Boom.study")
    back = pickle.loads(pickle.dumps(error))
    assert str(back) == str(error) and back.argument == "chunk"


# Anything a caller might pass by mistake.
_JUNK = st.one_of(
    st.none(),
    st.booleans(),
    st.integers(min_value=-(10**20), max_value=10**20),
    st.floats(allow_nan=True, allow_infinity=True),
    st.text(max_size=12),
    st.binary(max_size=12),
    st.lists(st.one_of(st.integers(-3, 3), st.floats(), st.text(max_size=2)), max_size=5),
    st.lists(st.lists(st.floats(-3, 3), max_size=5), max_size=3),
    st.builds(object),
    st.sampled_from(
        [
            np.full((2, 4), np.nan),
            np.zeros((3, 2)),
            np.zeros((0, 4)),
            np.zeros((1, 1, 1)),
            np.array(["a", "b"]),
            {"a": 1},
        ]
    ),
)

#: (name, call(boom, junk)): every public entry point, the junk in one argument.
ENTRY_POINTS = {
    "load": lambda b, x: boomkit.load(x),
    "load beams": lambda b, x: boomkit.load(BOOM_PATH, beams=x),
    "Boom": lambda b, x: boomkit.Boom(x),
    "check_q": lambda b, x: b.check_q(x),
    "check_poses": lambda b, x: b.check_poses(x),
    "pose q": lambda b, x: b.pose(x),
    "pose load": lambda b, x: b.pose(Q, load=x),
    "pose frame": lambda b, x: b.pose(Q, frame=x),
    "pose theory": lambda b, x: b.pose(Q, theory=x),
    "pose flag": lambda b, x: b.pose(Q, allow_large_deflection=x),
    "engine": lambda b, x: b.engine(load=x),
    "compensate q": lambda b, x: b.compensate(x),
    "compensate method": lambda b, x: b.compensate(Q, method=x),
    "compensate boom": lambda b, x: boomkit.compensate(x, Q),
    "study q": lambda b, x: b.study(x, methods=()),
    "study chunk": lambda b, x: b.study(POSES, chunk=x, methods=()),
    "study methods": lambda b, x: b.study(POSES, methods=x),
    "study client": lambda b, x: (
        b.study(POSES, client=x, methods=()) if not isinstance(x, str) else None
    ),  # a string is an address: the scheduler tests try those, on loopback
    "study fractions": lambda b, x: b.study(POSES, sensor_fractions=x, methods=()),
    "reach target": lambda b, x: b.reach(x),
    "reach pitch": lambda b, x: b.reach([15.0, 0.0, 8.0], pitch=x),
    "reach q_from": lambda b, x: b.reach([15.0, 0.0, 8.0], q_from=x),
    "reach weights": lambda b, x: b.reach([15.0, 0.0, 8.0], weights=x),
    "path waypoints": lambda b, x: b.path(x, step=1.0),
    "path step": lambda b, x: b.path([[15, 0, 8], [15, 1, 8]], step=x),
    "link_mass": lambda b, x: b.link_mass(x),
    "section_frames x": lambda b, x: b.section_frames(_state(b), "boom1", x),
    "calibrate": lambda b, x: boomkit.calibrate(b, x),
    "calibrate readings": lambda b, x: boomkit.calibrate(b, None, readings=x),
    "Readings gamma": lambda b, x: boomkit.Readings(q=POSES, fractions=(1.0,), gamma=x),
    "Measurements q": lambda b, x: boomkit.Measurements(q=x, deviation=np.zeros((2, 3))),
    "Inclinometers": lambda b, x: boomkit.Inclinometers(fractions=x),
    "Load payload": lambda b, x: boomkit.Load(payload=x),
    "read_spec": lambda b, x: boomkit.read_spec(x) if not isinstance(x, str) else None,
    "build_scene": lambda b, x: boomkit.build_scene(b, _state(b), b.compensate(Q), view=x),
}


@pytest.mark.parametrize("entry", list(ENTRY_POINTS))
def test_any_object_at_an_entry_point_is_a_result_or_a_boomkit_error(boom, entry):
    """Arbitrary objects in one argument: a result, or a one-line BoomkitError, nothing else."""
    call = ENTRY_POINTS[entry]

    @settings(max_examples=25, deadline=None, suppress_health_check=list(HealthCheck))
    @given(_JUNK)
    def check(junk):
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")  # a mimic or accuracy warning is a result
            try:
                call(boom, junk)
            except boomkit.ArgumentError as exc:
                assert "\n" not in str(exc)
            except boomkit.BoomkitError:
                pass  # (the command line makes any message one line)

    check()
