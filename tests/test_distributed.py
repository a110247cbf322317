"""Studies on a real Dask cluster of worker processes, and Parquet output."""

from __future__ import annotations

import io
import json
import os
import signal
import time
from pathlib import Path

import distributed
import numpy as np
import pyarrow.csv as pc
import pyarrow.parquet as pq
import pytest
from conftest import BOOM_URDF
from processes import BOOMKIT, PATIENCE, Command, open_in

import boomkit
from boomkit.calibration import with_luffing_stiffness
from boomkit.cli import main
from boomkit.errors import ImplausibleDeflection
from boomkit.rows import CsvRows
from boomkit.sensors import Inclinometers
from boomkit.study import Study, random_poses, run_study

BOOM = str(BOOM_URDF)


def _cluster():
    return distributed.LocalCluster(
        n_workers=2,
        threads_per_worker=1,
        processes=True,
        host="127.0.0.1",
        dashboard_address=":0",
        silence_logs=50,
    )


@pytest.fixture(scope="module")
def cluster():
    """A LocalCluster of two worker processes on 127.0.0.1."""
    with _cluster() as c:
        yield c


@pytest.fixture(scope="module")
def client(cluster):
    """A client of the shared cluster."""
    with distributed.Client(cluster, set_as_default=False) as c:
        yield c


class _Rows:
    """A RowWriter that keeps the CSV text, and calls ``after(k)`` after part k (0: header)."""

    cut = False

    def __init__(self, study, after=None):
        self.buffer = io.StringIO()
        self.csv = CsvRows(self.buffer, study.layout())
        self.parts = 0
        self.after = after

    def _done(self):
        if self.after is not None:
            self.after(self.parts)
        self.parts += 1

    def write_header(self):
        self.csv.write_header()
        self._done()

    def write(self, chunk, rows_so_far):
        self.csv.write(chunk, rows_so_far)
        self._done()

    @property
    def text(self):
        return self.buffer.getvalue()


def _study():
    return Study(
        urdf=BOOM,
        loads=(boomkit.Load(density=7000.0), boomkit.Load(density=19646.0)),
        methods=("exact", "paper"),
        sensors=Inclinometers(noise_deg=0.01),
        seed=3,
    )


def test_cli_study_on_the_cluster_writes_the_rows_of_one_process(cluster, tmp_path):
    """`study --scheduler` writes the same bytes as `--jobs 1` (noisy sensors too)."""
    common = ["study", BOOM, "--random", "5000", "--seed", "4", "--method", "exact", "paper"]
    common += ["--sensors", "--noise-deg", "0.01", "--density", "7000", "19646"]
    local, remote = tmp_path / "local.csv", tmp_path / "remote.csv"
    assert main([*common, "-o", str(local)]) == 0
    assert main([*common, "-o", str(remote), "--scheduler", cluster.scheduler_address]) == 0
    assert remote.read_bytes() == local.read_bytes()


def test_boom_study_with_a_client_gives_the_same_numbers(client, boom):
    """`Boom.study(client=…)` equals the local study to the last digit, every field."""
    poses = random_poses(boom, 3000, seed=9)
    load = boomkit.Load(payload=200.0)
    here, here_comp = boom.study(poses, load=load, methods=("exact", "paper"), chunk=500)
    there, there_comp = boom.study(
        poses, load=load, methods=("exact", "paper"), chunk=500, client=client
    )
    for name in here.__dataclass_fields__:
        assert np.array_equal(getattr(here, name), getattr(there, name)), name
    for m in ("exact", "paper"):
        for name in here_comp[m].__dataclass_fields__:
            assert np.array_equal(getattr(here_comp[m], name), getattr(there_comp[m], name))


def test_an_implausible_pose_is_named_by_its_index_from_the_cluster(client, boom):
    """A refusal raised on a worker comes back whole, naming the pose in the study."""
    poses = random_poses(boom, 1200, seed=2)
    soft = with_luffing_stiffness(boom, np.array([2.28e5, 2.74e7, 1.0e7]))
    with pytest.raises(ImplausibleDeflection) as local:
        soft.study(poses, chunk=400, methods=())
    with pytest.raises(ImplausibleDeflection) as remote:
        soft.study(poses, chunk=400, methods=(), client=client)
    assert remote.value.pose == local.value.pose
    assert str(remote.value) == str(local.value)


def test_a_worker_killed_mid_study_loses_and_repeats_no_row(tmp_path):
    """SIGKILL of a worker after the first chunk: Dask recomputes, the rows are whole."""
    study = _study()
    poses = random_poses(study.boom, 12_000, seed=5)
    reference = _Rows(study)
    run_study(study, poses, reference, chunk=400)
    with _cluster() as cluster, distributed.Client(cluster, set_as_default=False) as client:
        pids = list(client.run(os.getpid).values())
        killed = []

        def kill(k):
            if k == 2 and not killed:
                os.kill(pids[0], signal.SIGKILL)
                killed.append(pids[0])

        rows = _Rows(study, after=kill)
        summary = run_study(study, poses, rows, chunk=400, scheduler=client)
        assert killed and summary.rows == 2 * 12_000
        assert rows.text == reference.text


def _rows_written(path: Path) -> int:
    """Whole lines in the study's CSV so far, its header included."""
    try:
        return path.read_text().count("\n")
    except FileNotFoundError:
        return 0


def test_ctrl_c_cancels_the_cluster_work_and_leaves_whole_rows(cluster, client, tmp_path):
    """SIGINT mid-study: status 130, whole rows equal to the study's start, nothing left."""
    out = tmp_path / "big.csv"
    # Minutes of work on the cluster: it ends by the signal (or, if the test fails, the
    # kill, which drops the client and so its tasks).
    argv = [*BOOMKIT, "study", BOOM, "--random", "3000000", "--method", "exact", "-o", str(out)]
    with Command([*argv, "--scheduler", cluster.scheduler_address]) as process:
        # Rows back from the cluster: the study's Ctrl-C handling is in place.
        process.wait_until(lambda: _rows_written(out) > 3000, "3000 rows from the cluster")
        process.send(signal.SIGINT)
        code = process.finish()
        err = process.text()
    assert code == 130, err
    assert "a valid CSV" in err
    lines = out.read_text().splitlines()
    rows = len(lines) - 1
    assert 3000 <= rows < 3_000_000
    # The rows written are the study's first rows, computed locally on the same poses.
    study = Study(urdf=BOOM, methods=("exact",))
    poses = random_poses(study.boom, 3_000_000, seed=0)[:rows]
    expected = _Rows(study)
    run_study(study, poses, expected)
    assert "\n".join(lines) + "\n" == expected.text
    # Nothing of the study is left running on the cluster (a leak would keep them).
    deadline = time.monotonic() + PATIENCE
    while True:
        left = client.run_on_scheduler(lambda dask_scheduler: len(dask_scheduler.tasks))
        if left == 0 or time.monotonic() > deadline:
            break
        time.sleep(0.2)
    assert left == 0


def test_parquet_reads_back_as_the_csv_with_units_and_load_cases(tmp_path):
    """`-o x.parquet`: the CSV's numbers in typed columns, units and load cases in the schema."""
    common = ["study", BOOM, "--grid", "paper", "--method", "paper", "exact"]
    common += ["--density", "7000", "19646", "--payload", "0", "200"]
    csv_path, parquet_path = tmp_path / "s.csv", tmp_path / "s.parquet"
    assert main([*common, "-o", str(csv_path)]) == 0
    assert main([*common, "-o", str(parquet_path)]) == 0
    table = pq.read_table(parquet_path)
    text = pc.read_csv(csv_path, convert_options=pc.ConvertOptions(column_types=table.schema))
    assert table.num_rows == 216 * 4
    for name in table.column_names:
        if table.schema.field(name).type == "string":
            continue
        assert table[name].to_pylist() == text[name].to_pylist(), name
    assert str(table.schema.field("pose").type) == "int64"
    assert table.schema.field("deviation_m").metadata[b"unit"] == b"m"
    assert table.schema.field("gravity_tau1_Nm").metadata[b"unit"] == "N·m".encode()
    meta = json.loads(table.schema.metadata[b"boomkit"])
    assert [c["density_kg_m3"] for c in meta["load_cases"]] == [7000, 7000, 19646, 19646]
    assert meta["theory"] == "linear" and meta["methods"] == ["paper", "exact"]


def test_parquet_interrupted_reads_back_with_the_rows_done(tmp_path):
    """SIGINT on a Parquet study: status 130, and the file reads back with whole rows."""
    out = tmp_path / "big.parquet"
    # Most of a minute of work: it ends by the signal (or, if the test fails, the kill).
    argv = [*BOOMKIT, "study", BOOM, "--random", "3000000", "--method", "none", "-o", str(out)]

    with Command(argv) as process:

        def row_groups_written() -> bool:  # in the scratch, unnamed on Linux
            return any(size > 0 for size in open_in(process.pid, tmp_path))

        # A row group on disk: the study runs, with its Ctrl-C handling in place.
        process.wait_until(row_groups_written, "a first row group in the Parquet file")
        process.send(signal.SIGINT)
        code = process.finish()
        err = process.text()
    assert code == 130, err
    table = pq.read_table(out)
    assert 0 < table.num_rows < 3_000_000
    assert f"{table.num_rows} of 3000000 rows written" in err and "a valid Parquet file" in err
    assert table["pose"].to_pylist() == list(range(table.num_rows))
    assert not list(tmp_path.glob(".big.parquet.*"))


def test_a_row_group_is_not_cut_by_a_signal_another_thread_receives():
    """Ctrl-C waits for the row group even when a thread other than the main one gets it.

    The kernel gives a process's signal to any thread that does not block it (Arrow's,
    say), and Python then runs the handler in the main thread, mid-block: blocking it in
    the main thread alone let a Ctrl-C lose the first row group of a study.
    """
    import threading

    from boomkit.parquet import _signals_deferred

    finished = []
    with pytest.raises(KeyboardInterrupt):
        with _signals_deferred():
            sender = threading.Thread(target=os.kill, args=(os.getpid(), signal.SIGINT))
            sender.start()
            sender.join()
            sum(range(10_000))  # bytecodes, where a pending handler would run
            finished.append(True)
    assert finished == [True]


def test_a_killed_parquet_study_leaves_no_scratch_file(tmp_path):
    """SIGKILL mid-way through a Parquet study: no scratch file is left in the folder."""
    out = tmp_path / "big.parquet"
    argv = [*BOOMKIT, "study", BOOM, "--random", "3000000", "--method", "none", "-o", str(out)]
    with Command(argv) as process:
        process.wait_until(
            lambda: any(size > 0 for size in open_in(process.pid, tmp_path)),
            "a first row group in the Parquet file",
        )
        process.kill()  # SIGKILL to the whole group: no handler runs, nothing cleans up
    assert list(tmp_path.iterdir()) == []


def test_parquet_failure_leaves_no_file_and_keeps_an_old_one(tmp_path, capsys):
    """A Parquet study that fails leaves the file that was there as it was."""
    out = tmp_path / "s.parquet"
    out.write_bytes(b"old")
    code = main(["study", BOOM, "--grid", "paper", "--frame", "nope", "-o", str(out)])
    assert code == 2
    assert out.read_bytes() == b"old"
    assert [p.name for p in tmp_path.iterdir()] == ["s.parquet"]
    capsys.readouterr()


def test_scheduler_errors_are_one_line(capsys, tmp_path):
    """A malformed or unreachable scheduler: one line, status 2, no output file."""
    out = tmp_path / "s.csv"
    for address in ("nonsense", "tcp://127.0.0.1:1"):
        code = main(["study", BOOM, "--grid", "paper", "-o", str(out), "--scheduler", address])
        err = capsys.readouterr().err
        assert code == 2 and len(err.strip().splitlines()) == 1 and not out.exists()
