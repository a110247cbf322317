"""Pose studies: grids, random poses, load cases, CSV streaming, workers, plots."""

from __future__ import annotations

import csv
import io
import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
from conftest import BOOM_URDF
from processes import BOOMKIT, PATIENCE, Command, group_alive, kill_group

import boomkit
from boomkit.beam import tip_response
from boomkit.cli import main
from boomkit.sensors import Inclinometers, estimate, read
from boomkit.study import GridError, Study, load_cases, parse_grid, random_poses, run_study

BOOM = str(BOOM_URDF)


def _rows(path: Path) -> tuple[list[str], list[list[str]]]:
    with path.open(newline="") as handle:
        rows = list(csv.reader(handle))
    return rows[0], rows[1:]


def test_paper_grid_has_216_rows_per_load_case(tmp_path, capsys):
    """--grid paper at two densities gives 2 × 216 rows with unit-carrying columns."""
    out = tmp_path / "g.csv"
    code = main(
        [
            "study",
            BOOM,
            "--grid",
            "paper",
            "--density",
            "7000",
            "14000",
            "-o",
            str(out),
            "--method",
            "paper",
            "exact",
        ]
    )
    assert code == 0
    header, rows = _rows(out)
    assert len(rows) == 432
    for col in (
        "q1_deg",
        "deviation_m",
        "rigid_x_m",
        "boom1_w_m",
        "gravity_tau1_Nm",
        "static_tau1_Nm",
        "paper_dq1_rad",
        "exact_residual_m",
        "exact_limited",
    ):
        assert col in header
    assert {r[header.index("density_kg_m3")] for r in rows} == {"7000", "14000"}
    q1 = sorted({float(r[header.index("q1_deg")]) for r in rows})
    np.testing.assert_allclose(q1, [5, 21, 37, 53, 69, 85])
    assert max(float(r[header.index("exact_residual_m")]) for r in rows) < 1e-6
    assert "432 rows (2 load case(s))" in capsys.readouterr().err


def test_torque_columns_mean_what_pose_json_means(tmp_path, capsys):
    """gravity_tauK_Nm is g(q) and static_tauK_Nm adds the wind, as in `pose --json`."""
    out = tmp_path / "w.csv"
    argv = ["--wind-pressure", "300"]
    assert main(["study", BOOM, "--grid", "j1=5,j2=-5,j3=35", "-o", str(out), *argv]) == 0
    header, rows = _rows(out)
    capsys.readouterr()
    assert main(["pose", BOOM, "--q", "0", "5", "-5", "35", "--json", *argv]) == 0
    pose = json.loads(capsys.readouterr().out)
    for k in range(4):
        gravity = float(rows[0][header.index(f"gravity_tau{k}_Nm")])
        static = float(rows[0][header.index(f"static_tau{k}_Nm")])
        assert gravity == pytest.approx(pose["gravity_torque"][k], rel=1e-9, abs=1e-6)
        assert static == pytest.approx(pose["static_torque"][k], rel=1e-9, abs=1e-6)
    # The wind pushes sideways: the slewing joint holds it, gravity alone does not load it.
    assert abs(pose["gravity_torque"][0]) < 1e-6 and abs(pose["static_torque"][0]) > 1e4


def test_study_rows_match_the_per_pose_api(boom, tmp_path):
    """A row's numbers are Boom.pose's and compensate's for that pose."""
    out = tmp_path / "s.csv"
    assert (
        main(
            [
                "study",
                BOOM,
                "--grid",
                "j1=30,j2=-60,j3=20",
                "--method",
                "exact",
                "--sensors",
                "-o",
                str(out),
            ]
        )
        == 0
    )
    header, rows = _rows(out)
    assert len(rows) == 1
    row = dict(zip(header, rows[0], strict=True))
    state = boom.pose(np.radians([0, 30, -60, 20]))
    assert float(row["deviation_m"]) == pytest.approx(state.deviation, rel=1e-9)
    sag = -tip_response(state.links[0].stiffness, state.links[0].load)[0][1]
    assert float(row["boom1_w_m"]) == pytest.approx(sag, rel=1e-9)
    estimates = [
        estimate(i, r) for i, r in zip(state.links, read(boom, state, Inclinometers()), strict=True)
    ]
    assert float(row["boom2_fit_dtheta_rad"]) == pytest.approx(estimates[1].fit, rel=1e-9)


def test_spec_grid_is_the_product_of_its_parts(boom):
    """A SPEC multiplies its joints' values; joints not named stay at 0."""
    poses = parse_grid("j1=0:90:45,j2=-90|-30", boom)
    assert poses.shape == (6, 4)
    np.testing.assert_allclose(np.degrees(poses[:, 1]), [0, 0, 45, 45, 90, 90])
    np.testing.assert_allclose(np.degrees(poses[:, 2]), [-90, -30] * 3)
    assert np.all(poses[:, [0, 3]] == 0)
    np.testing.assert_allclose(np.degrees(parse_grid("q3=-7", boom))[0], [0, 0, 0, -7])


@pytest.mark.parametrize(
    ("spec", "message"),
    [
        ("jib=0:10:1", "grid part 'jib=0:10:1': unknown joint 'jib'; joints are slew, j1, j2, j3"),
        ("j1=0:90:0", "step must be > 0"),
        ("j1=90:0:5", "stop 0 is before start 90"),
        ("j1=0:ninety:5", "'ninety' is not a number"),
        ("j1=5|x", "'x' is not a number"),
        ("j1", "missing '='"),
        ("j1=0:5", "a range needs START:STOP:STEP"),
    ],
)
def test_bad_spec_gives_one_line_and_status_2(capsys, spec, message):
    """Bad SPECs are refused, naming the part that is wrong."""
    code = main(["study", BOOM, "--grid", spec])
    out, err = capsys.readouterr()
    assert code == 2 and out == "" and err.count("\n") == 1 and message in err, err
    with pytest.raises(GridError):
        parse_grid(spec, boomkit.load(BOOM))


def test_random_study_is_reproducible_with_a_seed(tmp_path):
    """The same seed gives the same CSV; another seed, another."""
    paths = [tmp_path / f"{k}.csv" for k in range(3)]
    for path, seed in zip(paths, (5, 5, 6), strict=True):
        assert main(["study", BOOM, "--random", "50", "--seed", str(seed), "-o", str(path)]) == 0
    assert paths[0].read_bytes() == paths[1].read_bytes()
    assert paths[0].read_bytes() != paths[2].read_bytes()


def test_two_workers_write_the_same_rows_as_one(boom):
    """--jobs 2 gives the same rows in the same order as one process (noisy sensors too)."""
    study = Study(
        urdf=BOOM,
        loads=load_cases([7000, 9000], [0, 100]),
        methods=("paper", "exact"),
        sensors=Inclinometers(noise_deg=0.01),
        seed=3,
    )
    poses = random_poses(boom, 700, seed=9)
    one, two = io.StringIO(), io.StringIO()
    s1 = run_study(study, poses, one, jobs=1, chunk=250)
    s2 = run_study(study, poses, two, jobs=2, chunk=250)
    assert s1.rows == s2.rows == 2800
    assert one.getvalue() == two.getvalue()


def test_outside_limits_are_skipped_and_counted(tmp_path, capsys):
    """Poses outside the ranges are skipped and counted, or kept when asked."""
    out = tmp_path / "o.csv"
    assert main(["study", BOOM, "--grid", "j1=-10|10|20", "-o", str(out)]) == 0
    assert len(_rows(out)[1]) == 2
    assert "1 pose(s) outside the joint limits skipped" in capsys.readouterr().err
    assert (
        main(["study", BOOM, "--grid", "j1=-10|10|20", "--allow-outside-limits", "-o", str(out)])
        == 0
    )
    assert len(_rows(out)[1]) == 3


def test_limited_compensation_is_kept_and_flagged(tmp_path, capsys):
    """A pose where compensation clamps a joint stays in the study, flagged."""
    out = tmp_path / "l.csv"
    assert main(["study", BOOM, "--grid", "j1=5,j2=-5,j3=35|40", "-o", str(out)]) == 0
    header, rows = _rows(out)
    assert [r[header.index("exact_limited")] for r in rows] == ["", "j3"]
    assert "1 row(s) with a joint clamped" in capsys.readouterr().err


def test_json_summary(tmp_path, capsys):
    """--json-summary prints rows, skips and the rate."""
    import json

    out = tmp_path / "j.csv"
    assert main(["study", BOOM, "--random", "20", "-o", str(out), "--json-summary"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert (
        data["rows"] == 20 and data["skipped_outside_limits"] == 0 and data["rows_per_second"] > 0
    )


def test_plots_are_written(tmp_path):
    """A three-joint grid gives deviation, compensation and sensor figures; and a load plot."""
    pytest.importorskip("matplotlib")
    plots = tmp_path / "plots"
    argv = [
        "study",
        BOOM,
        "--grid",
        "j1=5:85:40,j2=-175:-5:85,j3=-49|35",
        "--method",
        "paper",
        "--sensors",
    ]
    assert (
        main(
            [
                *argv,
                "--density",
                "7000",
                "14000",
                "--plots",
                str(plots),
                "-o",
                str(tmp_path / "p.csv"),
            ]
        )
        == 0
    )
    names = sorted(p.name for p in plots.iterdir())
    assert names == [
        "against_density.png",
        "compensation_j1_density-14000_payload-0.png",
        "compensation_j1_density-7000_payload-0.png",
        "deviation_density-14000_payload-0.png",
        "deviation_density-7000_payload-0.png",
        "sensor_error_boom1_density-14000_payload-0.png",
        "sensor_error_boom1_density-7000_payload-0.png",
    ]
    for path in plots.iterdir():
        assert path.stat().st_size > 10_000 and path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_random_studies_get_their_own_bounded_figures(tmp_path, capsys):
    """Random poses: a deviation map over reach and height and histograms, of a fixed size."""
    pytest.importorskip("matplotlib")
    from PIL import Image

    plots = tmp_path / "plots"
    argv = ["study", BOOM, "--random", "20000", "--method", "paper", "exact", "--plots", str(plots)]
    assert main([*argv, "-o", str(tmp_path / "r.csv")]) == 0
    assert "figure(s) to" in capsys.readouterr().err
    names = sorted(p.name for p in plots.iterdir())
    assert names == [
        "deviation_histogram_urdf-masses_payload-0.png",
        "deviation_map_urdf-masses_payload-0.png",
        "residual_histogram_urdf-masses_payload-0.png",
    ]
    for path in plots.iterdir():
        width, height = Image.open(path).size
        assert width <= 1200 and height <= 1200 and path.stat().st_size < 1_000_000


def test_a_one_joint_grid_gets_lines_and_the_load_plot_one_curve_per_payload(tmp_path):
    """One varying joint: line plots, not 'no figure'; two payloads: a curve for each."""
    pytest.importorskip("matplotlib")
    plots = tmp_path / "plots"
    argv = ["study", BOOM, "--grid", "j1=5:85:20", "--density", "7000", "9000"]
    assert (
        main([*argv, "--payload", "0", "200", "--plots", str(plots), "-o", str(tmp_path / "l.csv")])
        == 0
    )
    names = {p.name for p in plots.iterdir()}
    assert "deviation_density-7000_payload-200.png" in names and "against_density.png" in names
    assert "against_payload.png" in names


def _a_row_written(path: Path) -> bool:
    """Whether the study's CSV holds its first chunk of rows for good, after its header.

    The header is written before the study's signal handling is in place, the rows after,
    a chunk (:data:`boomkit.study.CHUNK` rows) at a time: a signal in the middle of a chunk
    cuts the file back to the chunks before it, so a row seen on disk (the file's buffer
    flushed part of the first chunk, or all of it while its write is still returning) may
    yet be taken back. A row of the second chunk on disk means the first one's write is
    done: that chunk stays.
    """
    from boomkit.study import CHUNK

    try:
        with path.open() as handle:
            lines = handle.read().split("\n")
    except FileNotFoundError:
        return False
    return len(lines) - 2 > CHUNK  # the header, then whole rows, then after the last \n


def test_interrupted_study_leaves_a_valid_csv(tmp_path):
    """Ctrl-C leaves the rows done so far as a valid CSV and says how many."""
    out = tmp_path / "big.csv"
    # A minute of work or more: it ends by the signal (or, if the test fails, the kill).
    argv = [*BOOMKIT, "study", BOOM, "--random", "2000000", "--method", "exact", "-o", str(out)]
    with Command(argv) as proc:
        proc.wait_until(lambda: _a_row_written(out), "a first chunk of rows in the CSV")
        proc.send(signal.SIGINT)
        code = proc.finish()
        err = proc.text()
    assert code == 130, err
    header, rows = _rows(out)
    assert 0 < len(rows) < 2_000_000
    assert all(len(r) == len(header) for r in rows)
    assert f"interrupted: {len(rows)} of 2000000 rows written to {out}" in err


def test_workers_stop_when_the_reader_goes_away():
    """`study --jobs 2 | head -1` ends when head does, not after the whole study."""
    proc = subprocess.Popen(
        [sys.executable, "-m", "boomkit.cli", "study", BOOM, "--random", "2000000", "--jobs", "2"],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        start_new_session=True,  # its own process group, with the workers: killed whole
    )
    try:
        assert proc.stdout is not None and proc.stderr is not None
        proc.stdout.readline()
        proc.stdout.close()  # what `head -1` does once it has its line
        started = time.monotonic()
        code = proc.wait(timeout=120)
        # The whole study would take well over a minute here; stopping takes seconds.
        assert time.monotonic() - started < 30
        assert code == 0 and b"Traceback" not in proc.stderr.read()
    finally:
        kill_group(proc)
        if proc.stderr is not None:
            proc.stderr.close()


def test_sigterm_ends_a_parallel_study_with_whole_rows_and_no_workers_left(tmp_path):
    """SIGTERM stops a --jobs 2 study as Ctrl-C does: whole rows, status 130, workers gone."""
    psutil = pytest.importorskip("psutil")
    out = tmp_path / "term.csv"
    argv = [*BOOMKIT, "study", BOOM, "--random", "2000000", "--jobs", "2", "-o", str(out)]
    with Command(argv) as proc:
        # A row comes from a worker: the pool is up, and SIGTERM is the study's to handle.
        proc.wait_until(lambda: _a_row_written(out), "a first chunk of rows in the CSV")
        workers = psutil.Process(proc.pid).children(recursive=True)
        assert workers
        proc.send(signal.SIGTERM)
        code = proc.finish()
        assert code == 130 and "a valid CSV" in proc.text(), proc.text()
        lines = out.read_text().splitlines()
        assert len(lines) > 1 and {len(line.split(",")) for line in lines} == {
            len(lines[0].split(","))
        }
        gone = psutil.wait_procs(workers, timeout=PATIENCE)[1]
        assert gone == [], f"workers left behind: {gone}"


@pytest.mark.skipif((os.cpu_count() or 1) < 2, reason="--jobs 2 is capped at one CPU")
def test_a_killed_parallel_study_leaves_no_process_behind(tmp_path):
    """`kill -9` of `study --jobs 2`: its workers and helpers end within seconds, not a minute."""
    out = tmp_path / "killed.csv"
    argv = [*BOOMKIT, "study", BOOM, "--random", "2000000", "--jobs", "2", "-o", str(out)]
    with Command(argv) as proc:
        # A row comes from a worker: the pool is up, with its workers and helpers.
        proc.wait_until(lambda: _a_row_written(out), "a first chunk of rows in the CSV")
        assert len(group_alive(proc.pid)) >= 3  # the command, two workers (and a tracker)
        os.kill(proc.pid, signal.SIGKILL)  # the command alone: no handler, no finally
        deadline = time.monotonic() + 10.0
        while (left := group_alive(proc.pid)) and time.monotonic() < deadline:
            time.sleep(0.05)  # waiting on a condition (processes ending), with a deadline
        assert left == [], f"left running after the command was killed: {left}"


def test_without_prctl_a_worker_watches_its_parent_and_dies_with_it():
    """Where PR_SET_PDEATHSIG is missing, a worker notices its parent gone within a second."""
    worker = (
        "import os, sys, time; sys.platform = 'elsewhere'  # no prctl: the watchdog\n"
        "from boomkit.pipeline import _die_with_parent\n"
        "_die_with_parent(os.getppid()); print('watching', flush=True); time.sleep(600)"
    )
    parent = (
        "import subprocess, sys, time\n"
        f"subprocess.Popen([sys.executable, '-c', {worker!r}]); time.sleep(600)"
    )
    with Command([sys.executable, "-c", parent]) as proc:
        proc.wait_for_line("watching", stream="stdout")
        os.kill(proc.pid, signal.SIGKILL)
        deadline = time.monotonic() + 10.0
        while (left := group_alive(proc.pid)) and time.monotonic() < deadline:
            time.sleep(0.05)  # waiting on a condition (the worker ending), with a deadline
        assert left == [], f"the worker outlived its parent: {left}"


def test_boom_study_and_the_cli_study_give_the_same_numbers_in_every_column(boom, tmp_path):
    """Every column of `boomkit study` is Boom.study's number for that pose, as written."""
    from boomkit.pipeline import sag_direction
    from boomkit.rows import as_written

    out = tmp_path / "s.csv"
    argv = ["study", BOOM, "--random", "300", "--seed", "3", "--method", "none", "paper"]
    argv += ["exact", "--density", "9000", "--payload", "150", "--line-mass", "12"]
    assert main([*argv, "-o", str(out)]) == 0
    header, rows = _rows(out)
    poses = random_poses(boom, 300, seed=3)
    load = boomkit.Load(density=9000.0, payload=150.0, line_mass=12.0)
    arrays, comps = boom.study(poses, load=load, methods=("none", "paper", "exact"), chunk=77)
    names = [f.name for f in boom.flex_links]
    expected: dict[str, np.ndarray] = {
        "pose": np.arange(300),
        "density_kg_m3": np.full(300, 9000.0),
        "payload_kg": np.full(300, 150.0),
        "line_mass_kg_m": np.full(300, 12.0),
        "deviation_m": arrays.deviation,
    }
    for k in range(4):
        expected[f"q{k}_deg"] = np.degrees(arrays.q[:, k])
        expected[f"gravity_tau{k}_Nm"] = arrays.gravity_torque[:, k]
        expected[f"static_tau{k}_Nm"] = arrays.static_torque[:, k]
    for j, axis in enumerate("xyz"):
        expected[f"rigid_{axis}_m"] = arrays.endpoint_rigid[:, j]
        expected[f"deflected_{axis}_m"] = arrays.endpoint_deflected[:, j]
    # Sag positive: along −y of a link reaching outward, +y of one folded back.
    down = sag_direction(boom.engine(load), boom.engine(load).evaluate(poses))
    for i, name in enumerate(names):
        expected[f"{name}_w_m"] = down[:, i] * arrays.tip_displacement[:, i, 1]
        expected[f"{name}_tip_rotation_rad"] = arrays.tip_rotation[:, i]
    limited: dict[str, list[str]] = {}
    for m, c in comps.items():
        for k in range(4):
            expected[f"{m}_dq{k}_rad"] = c.dq[:, k]
        expected[f"{m}_residual_m"] = c.residual
        expected[f"{m}_iterations"] = c.iterations
        limited[f"{m}_limited"] = [
            "|".join(n for n, hit in zip(boom.joint_names, row, strict=True) if hit)
            for row in c.limited
        ]
    assert set(header) == set(expected) | set(limited)
    for name in header:
        got = [r[header.index(name)] for r in rows]
        if name in limited:
            assert got == limited[name], name
        else:
            assert np.array_equal(np.array(got, dtype=float), as_written(expected[name])), name


def test_an_implausible_pose_is_left_out_and_counted_by_a_study_and_refused_by_boom_study(
    boom, tmp_path, capsys
):
    """One policy: the study writes the other rows and counts; Boom.study raises; both keep."""
    load = boomkit.Load(density=3e5)  # g/cm³ read as kg/m³, say: some poses sag absurdly
    poses = random_poses(boom, 200, seed=3)
    study = Study(urdf=BOOM, loads=(load,), methods=("paper",))
    text = io.StringIO()
    summary = run_study(study, poses, text)
    assert summary.refused == 16 and summary.rows == 200 - 16
    assert summary.first_refused[:3] == ((3, 0), (38, 0), (67, 0))
    written = [int(line.split(",")[0]) for line in text.getvalue().splitlines()[1:]]
    assert 3 not in written and len(written) == 184
    with pytest.raises(boomkit.ImplausibleDeflection, match="^pose 3: "):
        boom.study(poses, load=load, methods=("paper",))
    # The command line says so, and keeps them when asked.
    out = tmp_path / "s.csv"
    argv = ["study", BOOM, "--random", "200", "--seed", "3", "--density", "3e5"]
    assert main([*argv, "--method", "paper", "-o", str(out)]) == 0
    assert "16 pose(s) left out, deflecting beyond a quarter of the boom's length" in (
        capsys.readouterr().err
    )
    assert main([*argv, "--method", "paper", "--allow-large-deflection", "-o", str(out)]) == 0
    assert len(_rows(out)[1]) == 200 and "left out" not in capsys.readouterr().err
    kept, _ = boom.study(poses, load=load, methods=("paper",), allow_large_deflection=True)
    deviation = np.array([float(r[_rows(out)[0].index("deviation_m")]) for r in _rows(out)[1]])
    np.testing.assert_allclose(deviation, kept.deviation, rtol=1e-9)


def test_write_study_owns_the_output_and_says_where_the_rows_went(tmp_path, capsys):
    """write_study writes a CSV or, by its suffix, a Parquet file with the same numbers."""
    pq = pytest.importorskip("pyarrow.parquet")
    from boomkit.study import read_csv, write_study

    study = Study(urdf=BOOM, loads=load_cases(None, [0, 200]), methods=("paper",))
    poses = parse_grid("j1=5:85:40,j2=-90|-30", study.boom)
    csv_path, parquet_path = tmp_path / "s.csv", tmp_path / "s.parquet"
    one = write_study(study, poses, csv_path)
    two = write_study(study, poses, parquet_path)
    assert (one.output, one.kind, one.rows) == (str(csv_path), "CSV", 12)
    assert (two.output, two.kind, two.rows) == (str(parquet_path), "Parquet file", 12)
    header, numbers = read_csv(csv_path)
    assert read_csv(parquet_path)[0] == header
    np.testing.assert_array_equal(read_csv(parquet_path)[1], numbers)
    table = pq.read_table(parquet_path)
    # The empty density cell of the URDF masses is a null; clamped joints are strings.
    assert table["density_kg_m3"].null_count == 12
    assert table["paper_limited"].to_pylist() == [r[-1] for r in _rows(csv_path)[1]]
    assert write_study(study, poses, None).output == "stdout"
    assert capsys.readouterr().out.splitlines()[0] == ",".join(header)


def test_every_use_of_the_load_columns_asks_load_columns(tmp_path):
    """A load kind's columns (here wind's) reach the header, both files and the metadata."""
    pq = pytest.importorskip("pyarrow.parquet")
    from boomkit.study import write_study

    loads = tuple(boomkit.Load(wind_pressure=p) for p in (0.0, 250.0))
    study = Study(urdf=BOOM, loads=loads, methods=())
    poses = parse_grid("j1=5|45", study.boom)
    write_study(study, poses, tmp_path / "w.csv")
    write_study(study, poses, tmp_path / "w.parquet")
    header, rows = _rows(tmp_path / "w.csv")
    assert header[:5] == [
        "pose",
        "density_kg_m3",
        "payload_kg",
        "line_mass_kg_m",
        "wind_pressure_Pa",
    ]
    assert [r[4] for r in rows] == ["0", "0", "250", "250"]
    assert [r[6] for r in rows] == ["0", "0", "1", "1"]  # wind_direction_y
    table = pq.read_table(tmp_path / "w.parquet")
    assert table["wind_pressure_Pa"].to_pylist() == [0.0, 0.0, 250.0, 250.0]
    meta = json.loads(table.schema.metadata[b"boomkit"])
    assert [c["wind_pressure_Pa"] for c in meta["load_cases"]] == [0.0, 250.0]
    assert meta["load_cases"][1]["terms"] == [
        {"kind": "wind", "pressure": 250.0, "direction": [0.0, 1.0, 0.0], "links": None}
    ]


@pytest.mark.parametrize("seed", range(3))
def test_as_written_is_what_the_csv_text_reads_back(seed):
    """as_written(x) is float('%.10g' % x) for every x, ties and powers of ten too."""
    from boomkit.rows import ZERO, as_written

    rng = np.random.default_rng(seed)
    x = rng.standard_normal(200_000) * 10.0 ** rng.uniform(-14, 14, 200_000)
    ties = np.array([0.5, 2.5, 1.00000000005, 1.23456789125, 9.9999999995, 1e10, 1e-12])
    edge = [*ties, *-ties, *(10.0 ** np.arange(-12, 16)), 0.0, -0.0, np.nan, np.inf, -np.inf]
    x = np.concatenate([x, edge, np.nextafter(ties, 0), np.nextafter(ties, 10)])
    expected = np.array([0.0 if abs(v) < ZERO else float("%.10g" % v) for v in x])  # noqa: UP031 -- the CSV's format
    got = as_written(x)
    assert np.array_equal(got, expected, equal_nan=True)
    assert not np.signbit(got[np.abs(x) < ZERO]).any()


@pytest.mark.parametrize("q_deg", [(0, 5, -175, 35), (0, 53, -5, 35)], ids=["folded", "raised"])
def test_a_link_that_sags_has_a_positive_w_whichever_way_it_points(boom, tmp_path, q_deg):
    """LINK_w_m is sag positive, a link folded back beyond the vertical included.

    At j1 = 5°, j2 = −175° the second link points back and down (−170°): its beam y axis
    points down, and its sag once came out negative. Sag is the own tip deflection in the
    luffing plane towards the ground: the tip, moved by its own bending alone, goes down.
    """
    out = tmp_path / "s.csv"
    grid = ",".join(f"j{k}={v}" for k, v in enumerate(q_deg) if k)
    assert main(["study", BOOM, "--grid", grid, "--method", "none", "-o", str(out)]) == 0
    header, rows = _rows(out)
    row = dict(zip(header, rows[0], strict=True))
    state = boom.pose(np.radians(q_deg))
    for link in state.links:
        w = float(row[f"{link.name}_w_m"])
        down = -link.elastic_tip_displacement[2]  # base-frame z: the tip moving down
        assert down > 0 and w > 0, (link.name, w, down)
        assert w == pytest.approx(np.linalg.norm(link.elastic_tip_displacement[[0, 2]]), rel=1e-3)


# --- Poses clamped at a joint limit, in the plots and the summary ------------------------

#: A random study whose 'paper' residual is largest at a pose clamped at a joint limit.
CLAMPED_STUDY = ["--random", "3000", "--seed", "1", "--density", "19646"]


def _figures(monkeypatch) -> dict[str, object]:
    """The figures plot_study saves, by file name (kept open for the test to read)."""
    from matplotlib.figure import Figure

    saved: dict[str, object] = {}
    save = Figure.savefig

    def keep(fig, path, *args, **kwargs):
        saved[Path(path).name] = fig
        return save(fig, path, *args, **kwargs)

    monkeypatch.setattr(Figure, "savefig", keep)
    return saved


def _clamped_rows(path: Path, method: str) -> tuple[np.ndarray, np.ndarray]:
    """A method's residuals [mm] and whether it clamped a joint there, from the CSV."""
    header, rows = _rows(path)
    residual = np.array([float(r[header.index(f"{method}_residual_m")]) for r in rows]) * 1000
    return residual, np.array([r[header.index(f"{method}_limited")] != "" for r in rows])


def test_residual_histograms_draw_clamped_poses_apart_and_their_maximum_too(
    tmp_path, capsys, monkeypatch
):
    """The clamped poses are a stack of their own, labelled; both maxima are marked."""
    pytest.importorskip("matplotlib")
    figures = _figures(monkeypatch)
    out, plots = tmp_path / "r.csv", tmp_path / "plots"
    argv = ["study", BOOM, *CLAMPED_STUDY, "--method", "exact", "paper", "-o", str(out)]
    assert main([*argv, "--plots", str(plots)]) == 0
    residual, clamped = _clamped_rows(out, "paper")
    assert clamped[residual.argmax()], "the study no longer has its maximum at a clamped pose"
    figure = figures["residual_histogram_density-19646_payload-0.png"]
    axes = {ax.get_xlabel(): ax for ax in figure.axes}
    ax = axes["residual after 'paper' [mm]"]
    labels = [t.get_text() for t in ax.get_legend().get_texts()]
    assert f"clamped at a joint limit ({clamped.sum()} poses)" in labels
    # The clamped stack holds exactly the clamped poses; the grey one the others.
    stacks = {c.patches[0].get_label(): c for c in ax.containers if c.patches}
    counts = {label: sum(p.get_height() for p in c.patches) for label, c in stacks.items()}
    assert counts == {
        "_poses": (~clamped).sum(),
        f"clamped at a joint limit ({clamped.sum()} poses)": clamped.sum(),
    }
    red = stacks[f"clamped at a joint limit ({clamped.sum()} poses)"].patches[0]
    grey = stacks["_poses"].patches[0]
    assert red.get_facecolor() != grey.get_facecolor()
    # A tick per clamped pose, at its residual.
    ticks = [line for line in ax.lines if line.get_marker() == "|"]
    assert len(ticks) == 1
    np.testing.assert_allclose(np.sort(ticks[0].get_xdata()), np.sort(residual[clamped]))
    # The maximum says it is clamped; the largest of the others is drawn beside it.
    top = next(t for t in labels if t.startswith("maximum, clamped at a joint limit"))
    assert top.endswith(f"{residual.max():.3g} mm")
    free = next(t for t in labels if t.startswith("maximum where nothing was clamped"))
    assert free.endswith(f"{residual[~clamped].max():.3g} mm")


def test_a_study_summary_says_when_its_largest_residual_is_at_a_clamped_pose(tmp_path, capsys):
    """The summary line and --json-summary give the clamped maximum and the unclamped one."""
    out = tmp_path / "r.csv"
    argv = ["study", BOOM, *CLAMPED_STUDY, "--method", "paper", "none", "-o", str(out)]
    assert main([*argv, "--json-summary"]) == 0
    captured = capsys.readouterr()
    residual, clamped = _clamped_rows(out, "paper")
    header, rows = _rows(out)
    worst = int(rows[int(residual.argmax())][header.index("pose")])
    assert (
        f"largest residual: paper {residual.max():.3g} mm at a pose clamped at a joint limit "
        f"(pose {worst}; {residual[~clamped].max():.3g} mm where nothing was clamped)"
    ) in captured.err
    assert "none " not in captured.err.split("largest residual:")[1]  # no residual of its own
    top = json.loads(captured.out)["max_residual"]
    assert list(top) == ["paper"]
    assert top["paper"]["clamped_at_limit"] is True and top["paper"]["pose"] == worst
    assert top["paper"]["m"] * 1000 == pytest.approx(residual.max(), rel=1e-9)
    assert top["paper"]["unclamped_m"] * 1000 == pytest.approx(residual[~clamped].max(), rel=1e-9)


def test_an_unclamped_maximum_is_said_plainly(tmp_path, capsys):
    """No clamped pose at the maximum: the residual is given alone, no word of limits."""
    out = tmp_path / "g.csv"
    assert main(["study", BOOM, "--grid", "j1=5,j2=-5,j3=30|35", "-o", str(out)]) == 0
    err = capsys.readouterr().err
    assert "largest residual: exact " in err and "clamped at a joint limit" not in err


def test_method_none_draws_no_residual_histogram(tmp_path, monkeypatch):
    """--method none compensates nothing: the deviation's histogram only, no residual one."""
    pytest.importorskip("matplotlib")
    figures = _figures(monkeypatch)
    plots = tmp_path / "plots"
    argv = ["study", BOOM, "--random", "200", "--method", "none", "--plots", str(plots)]
    assert main([*argv, "-o", str(tmp_path / "n.csv")]) == 0
    names = sorted(p.name for p in plots.iterdir())
    assert names == [
        "deviation_histogram_urdf-masses_payload-0.png",
        "deviation_map_urdf-masses_payload-0.png",
    ]
    (figure,) = [f for n, f in figures.items() if "histogram" in n]
    assert [ax.get_xlabel() for ax in figure.axes] == ["deviation [mm]"]


def test_a_compensation_plot_marks_its_clamped_poses(tmp_path, monkeypatch):
    """Along a one-joint grid, the poses where the compensation clamps a joint are crossed."""
    pytest.importorskip("matplotlib")
    figures = _figures(monkeypatch)
    out, plots = tmp_path / "c.csv", tmp_path / "plots"
    assert main(["study", BOOM, "--grid", "j1=5,j2=-5,j3=30:40:2", "-o", str(out),
                 "--plots", str(plots)]) == 0  # fmt: skip
    header, rows = _rows(out)
    clamped = [float(r[header.index("q3_deg")]) for r in rows if r[header.index("exact_limited")]]
    assert clamped, "no pose of the grid is clamped any more"
    (ax,) = figures["compensation_j1_urdf-masses_payload-0.png"].axes
    (crosses,) = [line for line in ax.lines if line.get_label() == "clamped at a joint limit"]
    assert sorted(crosses.get_xdata()) == sorted(clamped)
    assert "clamped at a joint limit" in [t.get_text() for t in ax.get_legend().get_texts()]


def test_read_csv_gives_the_limited_columns_as_flags(tmp_path):
    """A METHOD_limited cell reads 1 where a joint was clamped, 0 where none (not NaN)."""
    from boomkit.study import read_csv

    out = tmp_path / "l.csv"
    assert main(["study", BOOM, "--grid", "j1=5,j2=-5,j3=35|40", "-o", str(out)]) == 0
    header, data = read_csv(out)
    assert data[:, header.index("exact_limited")].tolist() == [0.0, 1.0]


def test_the_load_plot_crosses_residual_maxima_at_clamped_poses(tmp_path, monkeypatch):
    """Against the density: a maximum at a clamped pose is crossed, the unclamped one drawn."""
    pytest.importorskip("matplotlib")
    figures = _figures(monkeypatch)
    out, plots = tmp_path / "d.csv", tmp_path / "plots"
    argv = ["study", BOOM, "--random", "3000", "--seed", "1", "--density", "7000", "19646"]
    assert main([*argv, "--method", "paper", "-o", str(out), "--plots", str(plots)]) == 0
    header, rows = _rows(out)
    residual, clamped = _clamped_rows(out, "paper")
    density = np.array([float(r[header.index("density_kg_m3")]) for r in rows])
    expected = []
    for level in (7000.0, 19646.0):
        at = density == level
        if clamped[at][residual[at].argmax()]:
            expected.append((level, residual[at].max()))
    assert expected, "no density's largest residual is at a clamped pose any more"
    (ax,) = figures["against_density.png"].axes
    (crosses,) = [line for line in ax.lines if line.get_label() == "max clamped at a joint limit"]
    np.testing.assert_allclose(np.column_stack(crosses.get_data()), expected)
    (free,) = [line for line in ax.lines if "max where nothing was clamped" in line.get_label()]
    np.testing.assert_allclose(
        free.get_ydata(), [residual[(density == d) & ~clamped].max() for d in (7000, 19646)]
    )


def test_the_summary_says_its_largest_deviation_is_the_best_of_the_sample(tmp_path, capsys):
    """A study names its largest deviation and its pose: a sample's, not a searched maximum.

    `boomkit worst`'s is larger; a Parquet study says the same as its CSV.
    """
    out = tmp_path / "r.csv"
    argv = ["study", BOOM, "--random", "500", "--density", "7000", "9000", "-o", str(out)]
    assert main(argv) == 0
    err = capsys.readouterr().err.splitlines()
    header, rows = _rows(out)
    column, pose = header.index("deviation_m"), header.index("pose")
    top = max(rows, key=lambda r: float(r[column]))
    assert err[-1] == (
        f"the largest deviation, {float(top[column]) * 1000:.1f} mm at pose {top[pose]}, is the "
        "best of the sample; `boomkit worst` searches for the maximum"
    )
    searched = boomkit.load(BOOM).worst("deviation", boomkit.Load(density=9000.0), samples=512)
    assert searched.value > float(top[column])
    parquet = tmp_path / "r.parquet"
    assert main([*argv[:-1], str(parquet)]) == 0
    assert capsys.readouterr().err.splitlines()[-1] == err[-1]
    # A study of no row says nothing of a maximum.
    study = Study(BOOM)
    summary = run_study(study, random_poses(study.boom, 20, 1), io.StringIO())
    assert summary.maximum_note.startswith("the largest deviation, ")
    empty = run_study(study, random_poses(study.boom, 20, 1)[:0], io.StringIO())
    assert empty.maximum_note == "" and empty.largest_pose == -1


def test_a_boom_with_section_moduli_and_f_y_gets_utilisation_columns(tmp_path: Path):
    """`LINK_utilisation` per link: each row's largest stress over f_y, as `pose` gives it."""
    from stressed_boom import stressed_urdf

    urdf = stressed_urdf(tmp_path)
    out = tmp_path / "rows.csv"
    args = ["study", str(urdf), "--random", "6", "--seed", "3", "--wind-pressure", "150"]
    assert main([*args, "-o", str(out), "--theory", "second-order"]) == 0
    rows = list(csv.DictReader(out.open()))
    boom = boomkit.load(urdf)
    names = [f.name for f in boom.flex_links]
    assert [c for c in rows[0] if c.endswith("_utilisation")] == [f"{n}_utilisation" for n in names]
    load = boomkit.Load(wind_pressure=150)
    for row in rows[:3]:
        q = np.radians([float(row[f"q{k}_deg"]) for k in range(len(boom.joint_names))])
        state = boom.pose(q, load=load, theory="second-order")
        for link in state.links:
            assert float(row[f"{link.name}_utilisation"]) == pytest.approx(
                link.utilisation, rel=1e-9
            )
    # Without f_y the boom has no utilisation, and no column: its rows are as before.
    bare_dir = tmp_path / "bare"
    bare_dir.mkdir()
    bare = stressed_urdf(bare_dir, f_y=None)
    assert main(["study", str(bare), "--random", "6", "--seed", "3", "-o", str(out)]) == 0
    plain = tmp_path / "plain.csv"
    assert main(["study", str(BOOM_URDF), "--random", "6", "--seed", "3", "-o", str(plain)]) == 0
    assert out.read_text().split("\n", 1)[0] == plain.read_text().split("\n", 1)[0]


@pytest.mark.parametrize("argv", [[], ["--theory", "second-order", "--jobs", "2"]])
def test_a_study_through_a_cylinders_dead_centre_leaves_those_poses_out(tmp_path, capsys, argv):
    """One pose a cylinder cannot hold is left out and counted, not the end of the study.

    The bundled boom's j1 driven by a cylinder from under the slewing joint to the span:
    at 90° it points through the joint (tests/test_drives.py has the physics).
    """
    path = tmp_path / "cyl.urdf"
    cylinder = '<cylinder joint="j1" parent_xyz="0 0 -1" child_xyz="1 0 0"/></robot>'
    path.write_text(BOOM_URDF.read_text().replace("</robot>", cylinder, 1))
    boom = boomkit.load(path)
    angles = [30.0, 60.0, 89.0, 89.9, 89.99, 90.0]
    out = tmp_path / "rows.csv"
    grid = f"j1={'|'.join(map(str, angles))},j2=-5,j3=35"
    assert main(["study", str(path), "--grid", grid, "-o", str(out), "--json-summary", *argv]) == 0
    printed, err = capsys.readouterr()
    theory = argv[1] if argv else "linear"
    held = []
    for a in angles:
        try:
            held.append(boom.pose(np.radians([0.0, a, -5.0, 35.0]), theory=theory))
        except boomkit.LoadError as exc:
            assert str(exc).startswith("the cylinder of joint 'j1'"), exc
    dead = len(angles) - len(held)
    assert 0 < dead < len(angles)
    assert f"; {dead} pose(s) with a cylinder at dead centre or beyond its reach left out" in err
    assert json.loads(printed)["refused_dead_centre"] == dead
    header, rows = _rows(out)
    assert len(rows) == len(held)
    column = header.index("deviation_m")
    for row, one in zip(rows, held, strict=True):
        assert float(row[column]) == pytest.approx(one.deviation, rel=1e-9)
