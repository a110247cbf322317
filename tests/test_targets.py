"""Endpoint targets and paths: checked against Pinocchio, finite differences and the beam model."""

from __future__ import annotations

import csv
import math
import signal

import numpy as np
import pinocchio as pin
import pytest
from checks import run_cli as _run
from conftest import BOOM_URDF
from hypothesis import HealthCheck, example, given, settings
from hypothesis import strategies as st
from processes import BOOMKIT, Command, open_in

import boomkit
from boomkit.deflection import Engine
from boomkit.errors import FileError, UnreachableTarget
from boomkit.model import Load
from boomkit.targets import (
    Solution,
    _chains,
    default_weights,
    read_waypoints,
    sample_polyline,
    solve,
)

BOOM = str(BOOM_URDF)
TARGET = np.array([15.0, 2.0, 8.0])
CONCRETE = Load(line_mass=29.5)


def _rigid_endpoint(boom, q):
    """The endpoint by Pinocchio's own forward kinematics of the URDF model."""
    model = boom.model
    data = model.createData()
    pin.framesForwardKinematics(model, data, np.asarray(q))
    return data.oMf[boom.boom_model.frame_id(boom.default_frame)].translation.copy()


@pytest.fixture(scope="module")
def reached(boom):
    """The reach of TARGET with concrete in the line."""
    return boom.reach(TARGET, load=CONCRETE)


def test_reach_puts_the_deflected_endpoint_on_target_by_the_pinocchio_backend(boom, reached):
    """The command, evaluated on the Pinocchio backend, puts the bent endpoint within 0.01 µm."""
    state = boom.pose(reached.q_command, load=CONCRETE)
    assert np.linalg.norm(state.endpoint_deflected - TARGET) < 1e-8
    assert reached.residual < 1e-8
    assert np.all(reached.q_command >= boom.lower) and np.all(reached.q_command <= boom.upper)


def test_rigid_ik_answer_is_on_target_by_pinocchio_fk_and_misses_when_bent(boom, reached):
    """The rigid IK answer meets the target in Pinocchio's FK; bent, it misses by the sag."""
    assert np.linalg.norm(_rigid_endpoint(boom, reached.rigid_q) - TARGET) < 1e-8
    bent = boom.pose(reached.rigid_q, load=CONCRETE).endpoint_deflected
    assert reached.rigid_miss == pytest.approx(np.linalg.norm(bent - TARGET), rel=1e-9)
    assert reached.rigid_miss > 0.05  # the 24 m boom sags decimetres under concrete


def _null_component(boom, q, q_from, endpoint):
    """W(q − q_from) along the null space of a finite-difference Jacobian, and its size."""
    h = 1e-6
    jac = np.empty((3, q.size))
    for k in range(q.size):
        step = np.zeros(q.size)
        step[k] = h
        jac[:, k] = (endpoint(q + step) - endpoint(q - step)) / (2 * h)
    gradient = default_weights(boom.lower, boom.upper) * (q - q_from)
    along = np.linalg.svd(jac)[2][3:]
    return float(np.abs(along @ gradient).max()), float(np.abs(gradient).max())


def test_rigid_ik_is_the_nearest_solution_to_q_from_by_finite_differences(boom, reached):
    """Rigid IK: W(q − q_from) lies in the row space of Pinocchio's FK Jacobian (by differences)."""
    null, size = _null_component(
        boom, reached.rigid_q, reached.q_from, lambda q: _rigid_endpoint(boom, q)
    )
    assert size > 1e-3  # a real pull: q_from is not itself a solution
    assert null < 1e-7 * size


def test_reach_is_the_nearest_solution_to_q_from_within_the_frozen_jacobian(boom, reached):
    """Bent: stationary to the accuracy of the frozen-deflection Jacobian (≈ sag/length)."""
    null, size = _null_component(
        boom,
        reached.q_command,
        reached.q_from,
        lambda q: boom.pose(q, load=CONCRETE).endpoint_deflected,
    )
    assert size > 1e-3
    state = boom.pose(reached.q_command, load=CONCRETE)
    assert null < state.deviation / sum(f.length for f in boom.flex_links) * size


def test_pitch_is_met_on_the_bent_centreline(boom):
    """With a pitch, the last link's bent tip tangent is inclined by it (beam-model centreline)."""
    pitch = math.radians(-60.0)
    result = boom.reach(TARGET, pitch=pitch, load=CONCRETE)
    state = boom.pose(result.q_command, load=CONCRETE)
    last = boom.flex_links[-1]
    _, tangent = boom.centreline(state, last.name, [state.link(last.name).length])
    assert math.asin(tangent[0, 2]) == pytest.approx(pitch, abs=1e-8)
    assert np.linalg.norm(state.endpoint_deflected - TARGET) < 1e-8


def test_reach_in_second_order_theory(boom):
    """A second-order reach is on target in second-order statics."""
    result = boom.reach(TARGET, load=Load(density=19646.0), theory="second-order")
    state = boom.pose(result.q_command, load=Load(density=19646.0), theory="second-order")
    assert np.linalg.norm(state.endpoint_deflected - TARGET) < 1e-8


def test_reach_recovers_random_poses(boom):
    """Targets made by the bent boom at random poses are reached (to 0.01 µm)."""
    rng = np.random.default_rng(7)
    q = rng.uniform(boom.lower, boom.upper, size=(6, 4))
    q[:, 1] = rng.uniform(0.2, 1.2, size=6)  # j1 away from the ground
    for row in q:
        target = boom.pose(row).endpoint_deflected
        result = boom.reach(target)
        assert result.residual < 1e-8


def test_unreachable_target_names_the_nearest_reachable_point(boom):
    """Beyond the reach: the error gives a point the boom does reach, and its distance."""
    with pytest.raises(UnreachableTarget) as info:
        boom.reach([40.0, 0.0, 8.0])
    err = info.value
    assert err.distance == pytest.approx(np.linalg.norm(np.subtract(err.target, err.nearest)))
    assert 40.0 - 24.0 < err.distance < 40.0
    assert boom.reach(err.nearest).residual < 1e-8


def test_the_nearest_reachable_point_is_no_farther_than_an_independent_scan(boom):
    """Out of reach, the point named is as near as any of a dense scan of the slew plane.

    The target (40, 0, 8) is in the plane slew = 0; the scan walks j1, j2, j3 over their
    ranges there, 1° apart, on the deflected boom, and refines its best by a
    coordinate search, independent of the solver. (It once named a point 23 mm off the
    plane, 0.6 mm farther than one in it.)
    """
    target = np.array([40.0, 0.0, 8.0])
    with pytest.raises(UnreachableTarget) as info:
        boom.reach(target)
    engine = boom.engine()
    lower, upper = boom.lower, boom.upper
    j1, j2, j3 = (np.radians(np.arange(lower[k], upper[k] + 1e-9, 1.0)) for k in (1, 2, 3))
    grid = np.stack(np.meshgrid(0.0, j1, j2, j3, indexing="ij"), axis=-1).reshape(-1, 4)
    grid = np.clip(grid, lower, upper)
    miss = np.linalg.norm(engine.evaluate(grid).endpoint_deflected - target, axis=1)
    best, q = float(miss.min()), grid[miss.argmin()].copy()
    for size in np.radians([0.5, 0.1, 0.02, 0.004, 0.001]):
        for _ in range(20):
            moves = np.array([q + d * size * np.eye(4)[k] for k in (1, 2, 3) for d in (-1, 1)])
            moves = np.clip(moves, lower, upper)
            d = np.linalg.norm(engine.evaluate(moves).endpoint_deflected - target, axis=1)
            if d.min() >= best:
                break
            best, q = float(d.min()), moves[d.argmin()]
    err = info.value
    assert err.distance <= best + 1e-7
    assert abs(err.nearest[1]) < 1e-5  # in the target's slew plane


def test_sampling_keeps_vertices_and_step(boom):
    """Samples are no further apart than the step, and every waypoint is one."""
    points = np.array([[10.0, 0, 5], [10.0, 1.05, 5], [8.0, 1.05, 3]])
    s, samples, _ = sample_polyline(points, 0.1)
    gaps = np.linalg.norm(np.diff(samples, axis=0), axis=1)
    assert gaps.max() <= 0.1 + 1e-12
    for p in points:
        assert np.min(np.linalg.norm(samples - p, axis=1)) < 1e-12
    assert s[-1] == pytest.approx(1.05 + math.hypot(2.0, 2.0))


def test_path_is_continuous_on_target_and_within_limits(boom):
    """Every sample's bent endpoint is on it (< 0.1 mm), joints move little and stay in range."""
    points = np.array([[15.0, -3.0, 8.0], [15.0, 3.0, 8.0], [11.0, 3.0, 4.0]])
    result = boom.path(points, step=0.25, load=CONCRETE)
    assert not result.stopped and result.q.shape[0] == result.planned
    check = boom.study(result.q, load=CONCRETE, methods=())[0]
    assert np.abs(check.endpoint_deflected - result.target).max() < 1e-7
    assert np.all(result.q >= boom.lower) and np.all(result.q <= boom.upper)
    assert np.abs(result.dq).max() < math.radians(2.0)
    assert result.rigid_miss.min() > 0.05
    rigid = np.array([_rigid_endpoint(boom, q) for q in result.rigid_q])
    assert np.abs(rigid - result.target).max() < 1e-7


def test_path_stops_at_an_unreachable_sample_with_the_samples_done(boom):
    """A path that runs out of reach stops there, keeping the samples before it."""
    result = boom.path(
        [[20.0, 0.0, 4.0], [30.0, 0.0, 4.0]], step=0.5, max_joint_step=math.radians(90.0)
    )
    assert result.stopped.startswith("sample ")
    assert "out of reach" in result.stopped
    assert 0 < result.q.shape[0] < result.planned
    assert result.miss.max() < 1e-7


def test_path_stops_at_a_jump(boom):
    """A joint asked to move more than max_joint_step between samples stops the path."""
    result = boom.path(
        [[15.0, 0.0, 8.0], [15.0, 3.0, 8.0]], step=1.0, max_joint_step=math.radians(1.0)
    )
    assert "would move" in result.stopped
    assert result.q.shape[0] == 1


def test_cli_reach_json(capsys):
    """``reach --json`` gives the command, the bent endpoint, the residual and the rigid IK."""
    import json

    code, out, _ = _run(capsys, "reach", BOOM, "--target", "15", "2", "8", "--json")
    assert code == 0
    data = json.loads(out)
    assert data["residual"] < 1e-8
    assert len(data["q_command"]) == 4
    assert np.linalg.norm(np.subtract(data["endpoint"]["deflected"], TARGET)) < 1e-8
    assert data["rigid_ik"]["miss"] > 0.01


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["--target", "40", "0", "8"], "out of reach"),
        (["--target", "nan", "0", "8"], "must be finite numbers"),
        (["--target", "15", "0", "8", "--pitch", "120"], "within ±90°"),
        (["--target", "15", "0", "8", "--from", "0", "10"], "--from needs 4 values"),
        (["--target", "15", "0", "8", "--from", "0", "100", "0", "0"], "outside"),
    ],
)
def test_cli_reach_refuses_bad_input(capsys, args, message):
    """Bad targets and options: one line on stderr, status 2."""
    code, out, err = _run(capsys, "reach", BOOM, *args)
    assert code == 2
    assert message in err
    assert len(err.strip().splitlines()) == 1 and out == ""


def test_cli_path_writes_the_trajectory(capsys, tmp_path):
    """``path`` writes one row per sample with commands, misses and changes."""
    waypoints = tmp_path / "w.csv"
    waypoints.write_text("x,y,z,pitch\n15,0,8,-60\n15,2,8,-60\n")
    out = tmp_path / "t.csv"
    code, text, _ = _run(
        capsys, "path", BOOM, "--waypoints", str(waypoints), "--step", "0.5", "-o", str(out)
    )
    assert code == 0 and "wrote" in text
    rows = list(csv.DictReader(out.open()))
    assert len(rows) == 5
    assert max(float(r["miss_m"]) for r in rows) < 1e-7
    assert {"q0_deg", "rigid_q3_deg", "rigid_ik_miss_m", "dq2_deg", "pitch_deg"} <= set(rows[0])
    assert float(rows[-1]["target_y_m"]) == pytest.approx(2.0)


def test_cli_path_stopped_keeps_the_samples_done(capsys, tmp_path):
    """A path that stops writes the samples done, says why in one line, and exits 1."""
    waypoints = tmp_path / "w.csv"
    waypoints.write_text("x,y,z\n20,0,4\n30,0,4\n")
    out = tmp_path / "t.csv"
    code, _, err = _run(
        capsys, "path", BOOM, "--waypoints", str(waypoints), "--step", "0.5",
        "--max-joint-step", "90", "-o", str(out),
    )  # fmt: skip
    assert code == 1
    assert "path stopped after" in err and len(err.strip().splitlines()) == 1
    rows = list(csv.DictReader(out.open()))
    assert 0 < len(rows) < 21


@pytest.mark.parametrize(
    ("waypoints", "step", "more", "samples"),
    [
        # Waypoints 1 µm apart: length over step says 0.02 samples, each one is a sample.
        ("".join(f"15,{k * 1e-6:.6f},8\n" for k in range(2001)), "0.1", ["--max-samples", "2000"],
         "2,001 samples"),
        ("15,0,8\n15,1,8\n", "1e-6", [], "1,000,001 samples"),
    ],
)  # fmt: skip
def test_cli_path_counts_its_samples_and_refuses_too_many(
    capsys, tmp_path, waypoints, step, more, samples
):
    """Samples are counted, waypoints included, before any work: one line, status 2."""
    path = tmp_path / "w.csv"
    path.write_text("x,y,z\n" + waypoints)
    out = tmp_path / "t.csv"
    argv = ["path", BOOM, "--waypoints", str(path), "--step", step, *more, "-o", str(out)]
    code, text, err = _run(capsys, *argv)
    assert code == 2 and text == "" and err.count("\n") == 1, err
    assert samples in err and "--max-samples" in err and "ms a sample" in err
    assert not out.exists() and sorted(tmp_path.iterdir()) == [path]


def test_ctrl_c_during_a_path_leaves_the_old_output_as_it_was(tmp_path):
    """The rows stream to a scratch beside -o; Ctrl-C drops it, and -o is as it was."""
    path = tmp_path / "w.csv"
    path.write_text("x,y,z\n15,-3,8\n15,3,8\n")
    out = tmp_path / "t.csv"
    out.write_text("old\n")
    argv = [*BOOMKIT, "path", BOOM, "--waypoints", str(path), "--step", "0.001", "-o", str(out)]

    with Command(argv) as proc:
        # The first block of rows is in the scratch beside -o (unnamed on Linux, so
        # looked for among what the process has open): the path is under way.
        proc.wait_until(
            lambda: any(size > 0 for size in open_in(proc.pid, tmp_path)),
            "rows in the scratch beside -o",
        )
        proc.send(signal.SIGINT)
        code = proc.finish()
        err = proc.text()
    assert code == 130 and "interrupted" in err, err
    assert out.read_text() == "old\n" and sorted(tmp_path.iterdir()) == [out, path]


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ("x,y\n1,2\n", "missing column(s) z"),
        ("x,y,z,roll\n1,2,3,4\n", "unknown column(s) roll"),
        ("x,y,z\n1,2,oops\n", "row 2, column 'z'"),
        ("x,y,z\n", "no rows after the header"),
        ("x,x,y,z\n1,1,2,3\n", "appear more than once"),
    ],
)
def test_cli_path_refuses_bad_waypoints_and_writes_nothing(capsys, tmp_path, text, message):
    """A bad waypoint file: one line, status 2, no output file."""
    waypoints = tmp_path / "w.csv"
    waypoints.write_text(text)
    out = tmp_path / "t.csv"
    code, _, err = _run(capsys, "path", BOOM, "--waypoints", str(waypoints), "-o", str(out))
    assert code == 2 and message in err
    assert not out.exists()


@settings(
    max_examples=60, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture]
)
@given(st.text(alphabet="xyzpitch,.-e0123456789 \n\t\"'", max_size=80))
def test_waypoint_reader_reads_or_refuses(tmp_path, text):
    """Any text is either read as finite waypoints or refused with a FileError."""
    path = tmp_path / "w.csv"
    path.write_text(text)
    try:
        points, pitch = read_waypoints(path)
    except FileError:
        return
    assert points.ndim == 2 and points.shape[1] == 3 and np.isfinite(points).all()
    assert pitch is None or pitch.shape == (points.shape[0],)


#: Cells a careless or hostile CSV holds: numbers, non-numbers, odd spellings, text.
CELLS = st.one_of(
    st.sampled_from(["1", "-2.5", "1e3", "nan", "inf", "-inf", "", " ", "x", "1_0", "0x10",
                     "١", '"1,2"', "1e999", "linear", "slew|j1|j2|j3", "boom_24m_3r"]),
    st.text(max_size=6),
)  # fmt: skip


@st.composite
def csv_texts(draw: st.DrawFn, columns: list[str]) -> str:
    """CSV text whose header mixes known columns (some repeated, some missing) and others."""
    names = st.one_of(st.sampled_from(columns), st.text(max_size=5))
    header = draw(st.lists(names, max_size=len(columns) + 2))
    width = st.integers(0, len(header) + 1)
    rows = draw(st.lists(width.flatmap(lambda k: st.lists(CELLS, min_size=k, max_size=k)),
                         max_size=4))  # fmt: skip
    return "".join(",".join(r) + "\n" for r in [header, *rows])


def _one_line_refusal_or(read, path) -> object:
    """``read(path)``, or None for a BoomkitError of one line; anything else fails."""
    try:
        return read(path)
    except boomkit.BoomkitError as exc:
        assert "\n" not in str(exc).strip(), str(exc)
        return None


WAYPOINT_COLUMNS = ["x", "y", "z", "pitch"]


@settings(
    max_examples=80, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture]
)
@given(st.one_of(st.text(max_size=80), csv_texts(WAYPOINT_COLUMNS), st.binary(max_size=40)))
def test_any_waypoint_file_is_read_or_refused_in_one_line(tmp_path, text):
    """Arbitrary text or bytes: finite waypoints, or one line of BoomkitError, nothing else."""
    path = tmp_path / "w.csv"
    if isinstance(text, bytes):
        path.write_bytes(text)
    else:
        path.write_text(text, encoding="utf-8")
    got = _one_line_refusal_or(read_waypoints, path)
    if got is not None:
        points, pitch = got
        assert points.ndim == 2 and points.shape[1] == 3 and np.isfinite(points).all()
        assert pitch is None or (pitch.shape == (points.shape[0],) and np.isfinite(pitch).all())


TRAJECTORY_COLUMNS = [
    "sample", "s_m", *(f"target_{a}_m" for a in "xyz"), *(f"q{k}_deg" for k in range(5)),
    *(f"rigid_q{k}_deg" for k in range(5)), "dq0_deg", "q0_m", "boom", "joints", "theory",
    "density_kg_m3", "payload_kg", "line_mass_kg_m", "wind_pressure_Pa",
]  # fmt: skip


def _a_trajectory_text() -> str:
    """A trajectory of three samples as `boomkit path` writes it, for mutating."""
    from boomkit.targets import Trajectory, path_csv

    q = np.radians([[0.0, 60.0, -50.0, -70.0], [1.0, 60.0, -50.0, -70.0], [2.0, 60, -50, -70]])
    xyz = np.array([[15.0, 0.0, 8.0], [15.0, 0.3, 8.0], [15.0, 0.6, 8.0]])
    path = Trajectory(
        joint_names=("slew", "j1", "j2", "j3"), theory="linear", s=np.array([0.0, 0.3, 0.6]),
        target=xyz, pitch_target=None, q=q, endpoint=xyz, rigid_q=q,
        rigid_endpoint_deflected=xyz, planned=3, load=Load(line_mass=29.5), boom="boom_24m_3r",
    )  # fmt: skip
    return path_csv(path, np.ones(4, dtype=bool))


TRAJECTORY_TEXT = _a_trajectory_text()


@st.composite
def mutated_trajectories(draw: st.DrawFn) -> str:
    """A written trajectory with some cells replaced, a column dropped, rows cut short."""
    rows = [line.split(",") for line in TRAJECTORY_TEXT.splitlines()]
    for _ in range(draw(st.integers(0, 4))):
        r = draw(st.integers(0, len(rows) - 1))
        c = draw(st.integers(0, len(rows[r]) - 1))
        rows[r][c] = draw(CELLS)
    if draw(st.booleans()):
        c = draw(st.integers(0, len(rows[0]) - 1))
        rows = [row[:c] + row[c + 1 :] for row in rows]
    if draw(st.booleans()):
        r = draw(st.integers(1, len(rows) - 1))
        rows[r] = rows[r][: draw(st.integers(0, len(rows[r])))]
    return "".join(",".join(row) + "\n" for row in rows)


def test_the_mutated_trajectories_start_from_a_readable_one(tmp_path):
    """The unmutated text is read back: the mutations start from a valid trajectory."""
    from boomkit.targets import read_trajectory

    path = tmp_path / "t.csv"
    path.write_text(TRAJECTORY_TEXT)
    samples, q, _ = read_trajectory(path, ("slew", "j1", "j2", "j3"), np.ones(4, dtype=bool))
    assert samples.shape == (3, 3) and np.degrees(q[2, 0]) == pytest.approx(2.0)


@settings(
    max_examples=80, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture]
)
@given(
    st.one_of(
        st.text(max_size=80),
        csv_texts(TRAJECTORY_COLUMNS),
        st.binary(max_size=40),
        mutated_trajectories(),
    )
)
def test_any_trajectory_file_is_read_or_refused_in_one_line(tmp_path, text):
    """`view --path`'s reader: a trajectory, or one line of BoomkitError, nothing else."""
    import warnings

    from boomkit.targets import read_trajectory

    path = tmp_path / "t.csv"
    if isinstance(text, bytes):
        path.write_bytes(text)
    else:
        path.write_text(text, encoding="utf-8")
    names, angular = ("slew", "j1", "j2", "j3"), np.ones(4, dtype=bool)
    with warnings.catch_warnings(record=True) as said:
        warnings.simplefilter("always")
        got = _one_line_refusal_or(
            lambda p: read_trajectory(p, names, angular, Load(), "linear"), path
        )
    assert all("\n" not in str(w.message) for w in said)
    if got is not None:
        samples, q, rigid = got
        k = samples.shape[0]
        assert samples.shape == (k, 3) and q.shape == rigid.shape == (k, 4)
        assert np.isfinite(samples).all() and np.isfinite(q).all() and np.isfinite(rigid).all()


def test_boom_path_attribute_is_the_method_and_urdf_path_the_file(boom):
    """``Boom.path`` is the trajectory method; the URDF file is ``Boom.urdf_path``."""
    assert boom.urdf_path == BOOM_URDF
    assert callable(boom.path)
    assert isinstance(boomkit.load(BOOM_URDF).urdf_path.name, str)


@settings(
    max_examples=25, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture]
)
@given(
    st.lists(
        st.one_of(
            st.floats(allow_nan=True, allow_infinity=True),
            st.floats(min_value=-40, max_value=40),
        ),
        min_size=3,
        max_size=3,
    )
)
@example([0.0, 0.0, -math.inf])  # "-inf" was taken for an option
def test_cli_reach_answers_or_refuses_any_target(capsys, xyz):
    """Any three numbers: a command on target (status 0) or one line and status 2."""
    args = ["reach", BOOM, "--target", *[repr(v) for v in xyz], "--json"]
    code, out, err = _run(capsys, *args)
    if code == 0:
        import json

        assert json.loads(out)["residual"] < 1e-8
    else:
        assert code == 2 and out == "" and len(err.strip().splitlines()) == 1
        assert err.startswith("boomkit: error: ")


def test_a_unit_slip_is_refused_not_reported_out_of_reach(capsys, tmp_path):
    """EI a million times too small: reach and path refuse it as pose does (status 2)."""
    soft = tmp_path / "soft.urdf"
    soft.write_text(BOOM_URDF.read_text().replace('EI="2.28e+08"', 'EI="2.28e+02"', 1))
    waypoints = tmp_path / "w.csv"
    waypoints.write_text("x,y,z\n15,0,8\n15,1,8\n")
    out = tmp_path / "t.csv"
    for argv in (
        ["reach", str(soft), "--target", "15", "2", "8"],
        ["path", str(soft), "--waypoints", str(waypoints), "-o", str(out)],
    ):
        code, _, err = _run(capsys, *argv)
        assert code == 2 and "likelier a unit slip" in err and "out of reach" not in err
    assert not out.exists()


def test_a_target_only_the_bent_boom_reaches(boom):
    """The sagging tip of the extended boom lies outside the rigid workspace: still reached."""
    target = boom.pose(np.zeros(4)).endpoint_deflected
    result = boom.reach(target)
    assert result.residual < 1e-8
    assert not result.rigid_reaches
    assert result.rigid_miss > 0.1


def _solve_fields(sol):
    return {name: getattr(sol, name) for name in Solution.__dataclass_fields__}


@pytest.mark.parametrize("rows", [1, 2])
def test_a_solve_from_the_last_answer_reuses_its_evaluation_bit_for_bit(boom, monkeypatch, rows):
    """A solve that starts where the last ended evaluates once less, to the same bits.

    One bent row (the target compensator's next cycle), or a bent and a rigid one (a
    path's next sample, the two ending in different iterations): the answer, iterations
    and flags are those of the same solve with nothing kept.
    """
    engine = boom.engine(CONCRETE)
    calls = []
    evaluation = Engine.evaluation

    def counted(self, q, *args, **kwargs):
        calls.append(q.copy())
        return evaluation(self, q, *args, **kwargs)

    flags = np.array([True, False])[:rows]
    line = boom.path([[15.0, -1.0, 8.0], [15.0, 1.0, 8.0]], step=0.5, load=CONCRETE)
    start = np.stack([line.q[1], line.rigid_q[1]])[:rows]
    targets = np.repeat(line.target[2:4], 2, axis=0).reshape(2, 2, 3)[:, :rows]
    monkeypatch.setattr(Engine, "evaluation", counted)
    first = solve(engine, targets[0], start, start, None, flags)
    assert first.met.all()
    # The two rows end in different iterations: what is kept is each one's last.
    assert rows == 1 or first.iterations[0] != first.iterations[1]
    calls.clear()
    warm = solve(engine, targets[1], first.q, first.q, None, flags)
    warm_calls = len(calls)
    _chains(engine)._last = None  # nothing kept
    calls.clear()
    cold = solve(engine, targets[1], first.q, first.q, None, flags)
    assert warm_calls == len(calls) - 1
    np.testing.assert_array_equal(calls[0], first.q)  # the one the warm solve skipped
    for name, value in _solve_fields(cold).items():
        np.testing.assert_array_equal(getattr(warm, name), value, err_msg=name)
    assert warm.met.all() and (warm.iterations > 1).all()


def test_a_path_is_its_samples_solved_one_by_one(boom):
    """Each sample of a path is the solve of it from the last sample's answers, alone."""
    points = np.array([[15.0, -1.0, 8.0], [15.0, 1.0, 8.0]])
    result = boom.path(points, step=0.5, load=CONCRETE)
    engine = boom.engine(CONCRETE)
    assert not result.stopped and result.q.shape[0] == 5
    flags = np.array([True, False])
    for k in range(1, result.q.shape[0]):
        previous = np.stack([result.q[k - 1], result.rigid_q[k - 1]])
        _chains(engine)._last = None
        one = solve(engine, np.repeat(result.target[k : k + 1], 2, axis=0), previous,
                    previous, None, flags, default_weights(boom.lower, boom.upper))  # fmt: skip
        np.testing.assert_array_equal(one.q[0], result.q[k])
        np.testing.assert_array_equal(one.q[1], result.rigid_q[k])
        np.testing.assert_array_equal(one.endpoint[0], result.endpoint[k])
