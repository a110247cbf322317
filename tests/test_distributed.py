"""Studies on a real Dask cluster of worker processes, and Parquet output."""

from __future__ import annotations

import contextlib
import io
import json
import os
import signal
import socket
import subprocess
import threading
import time
from pathlib import Path

import distributed
import numpy as np
import pyarrow.csv as pc
import pyarrow.parquet as pq
import pytest
from conftest import BOOM_URDF, ROOT
from hypothesis import given, settings
from hypothesis import strategies as st
from processes import BOOMKIT, PATIENCE, Command, open_in

import boomkit
from boomkit.calibration import with_luffing_stiffness
from boomkit.cli import main
from boomkit.cluster import CONNECT_TIMEOUT, connect, parse_address, probe
from boomkit.errors import ImplausibleDeflection, SchedulerError
from boomkit.rows import CsvRows
from boomkit.sensors import Inclinometers
from boomkit.study import Study, random_poses, run_study

BOOM = str(BOOM_URDF)
SPEC = ROOT / "urdf" / "specs" / "boom_36m_4r.toml"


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
        assert np.array_equal(getattr(here, name), getattr(there, name), equal_nan=True), name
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

    from boomkit.files import signals_deferred as _signals_deferred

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


class _Endpoint:
    """Something that is not Dask, listening on 127.0.0.1 (the tests' only host).

    Kinds: ``http`` (an HTTP server: reads a request, answers 400), ``silent``
    (accepts and never answers), ``close`` (closes at once), ``garbage`` (sends bytes
    that are no Dask frame, then holds the connection).
    """

    def __init__(self, kind):
        self.kind = kind
        self.server = socket.create_server(("127.0.0.1", 0))
        self.server.settimeout(0.1)
        self.address = f"tcp://127.0.0.1:{self.server.getsockname()[1]}"
        self.stop = threading.Event()
        self.held = []
        self.thread = threading.Thread(target=self._serve, daemon=True)

    def _serve(self):
        while not self.stop.is_set():
            try:
                conn, _ = self.server.accept()
            except TimeoutError:
                continue
            if self.kind == "close":
                conn.close()
                continue
            if self.kind == "http":
                conn.settimeout(5)
                with contextlib.suppress(OSError):
                    conn.recv(65536)
                    conn.sendall(b"HTTP/1.1 400 Bad Request\r\nContent-Length: 0\r\n\r\n")
            elif self.kind == "garbage":
                with contextlib.suppress(OSError):
                    conn.sendall(b"\xff" * 64)
            self.held.append(conn)

    def __enter__(self):
        self.thread.start()
        return self

    def __exit__(self, *exc):
        self.stop.set()
        self.thread.join()
        for conn in self.held:
            conn.close()
        self.server.close()


def _one_line_refusal(argv, capsys, out):
    started = time.monotonic()
    code = main(argv)
    seconds = time.monotonic() - started
    err = capsys.readouterr().err
    assert code == 2, err
    assert len(err.strip().splitlines()) == 1 and "Traceback" not in err, err
    assert not out.exists()
    # The design is CONNECT_TIMEOUT (5 s); the bound only catches a hang.
    assert seconds < 30, seconds
    return err


@pytest.mark.parametrize("kind", ["http", "silent", "close", "garbage"])
@pytest.mark.parametrize("command", ["study", "sweep"])
def test_an_endpoint_that_is_not_dask_is_refused_in_one_line(kind, command, capsys, tmp_path):
    """An HTTP server, a silent listener, one that closes, one that sends garbage: exit 2."""
    out = tmp_path / "s.csv"
    with _Endpoint(kind) as endpoint:
        if command == "study":
            argv = ["study", BOOM, "--grid", "paper", "-o", str(out)]
        else:
            argv = ["sweep", str(SPEC), "--vary", "end_hose.mass=0|120", "--random", "5"]
            argv += ["-o", str(out)]
        err = _one_line_refusal([*argv, "--scheduler", endpoint.address], capsys, out)
    assert endpoint.address in err
    expected = {
        "http": "an HTTP server answers there",
        "silent": "said nothing within",
        "close": "closed the connection",
        "garbage": "does not speak Dask's protocol",
    }
    assert expected[kind] in err


def test_boom_study_given_an_address_of_no_scheduler_raises_a_scheduler_error(boom):
    """The Python API refuses it the same way, a SchedulerError (a BoomkitError)."""
    with _Endpoint("http") as endpoint, pytest.raises(SchedulerError, match="HTTP server"):
        boom.study(np.radians([[0.0, 37.0, -5.0, 35.0]]), client=endpoint.address)


def test_a_tls_scheduler_without_certificates_is_one_line_and_no_traceback(tmp_path):
    """`--scheduler tls://…`: one line naming TLS, status 2, no Client.__del__ traceback."""
    out = tmp_path / "s.csv"
    with _Endpoint("silent") as endpoint:
        address = endpoint.address.replace("tcp://", "tls://")
        argv = [*BOOMKIT, "study", BOOM, "--grid", "paper", "-o", str(out), "--scheduler", address]
        done = subprocess.run(argv, capture_output=True, text=True, timeout=PATIENCE)
    assert done.returncode == 2, done.stderr
    assert len(done.stderr.strip().splitlines()) == 1, done.stderr
    assert "TLS" in done.stderr and "Traceback" not in done.stderr and not done.stdout
    assert not out.exists()


def test_a_real_scheduler_passes_the_probe(cluster):
    """The handshake probe accepts a real scheduler at once."""
    probe(cluster.scheduler_address, time.monotonic() + CONNECT_TIMEOUT)


_LOOPBACK = st.sampled_from(["127.0.0.1", "[::1]"])
# No digits: a piece after the port cannot make it another (a listening) port.
_PIECES = st.text(alphabet="tcpslw:/[]@.#? x", max_size=6)


@settings(max_examples=60, deadline=None)
@given(st.one_of(st.text(max_size=40), st.binary(max_size=10), st.integers(), st.none()))
def test_any_scheduler_text_is_parsed_or_refused_in_one_line(address):
    """Any value: a (scheme, host, port) found in it whole, or a one-line SchedulerError."""
    try:
        scheme, host, port = parse_address(address)
    except SchedulerError as exc:
        assert "\n" not in str(exc) and "tcp://HOST:PORT" in str(exc)
        return
    assert isinstance(address, str) and address.startswith(f"{scheme}://")
    assert address.endswith(f":{port}") and host in address and 0 < port < 65536


@settings(max_examples=40, deadline=None)
@given(
    st.sampled_from(["tcp", "tls", "ws", "wss", "TCP", "http", "tcp:/", ""]),
    _LOOPBACK,
    st.integers(min_value=-2, max_value=70_000),
    _PIECES,
    _PIECES,
)
def test_mangled_loopback_addresses_are_refused_or_probe_only_loopback(
    scheme, host, port, before, after
):
    """Mangled loopback addresses: a one-line refusal, and a connection only to loopback.

    The strategy's only hosts are loopback; the socket layer is watched so that any
    connection elsewhere fails the test instead of leaving the machine.
    """
    tried = []
    real = socket.create_connection

    def watched(where, *args, **kwargs):
        tried.append(where[0])
        assert where[0] in ("127.0.0.1", "::1"), where
        return real(where, *args, **kwargs)

    # Nothing listens on the port a closed listener had: every attempt is refused.
    closed = socket.create_server(("127.0.0.1", 0))
    free = closed.getsockname()[1]
    closed.close()
    address = f"{before}{scheme}://{host}:{free if 0 < port < 65536 else port}{after}"
    with pytest.MonkeyPatch.context() as patch:
        patch.setattr(socket, "create_connection", watched)
        with pytest.raises(SchedulerError) as info:
            connect(address)
    assert "\n" not in str(info.value)
    assert all(h in ("127.0.0.1", "::1") for h in tried)


def _set_tempdir(folder):
    import tempfile

    previous, tempfile.tempdir = tempfile.tempdir, folder
    return previous


def test_a_cluster_study_leaves_no_scratch_folder_on_the_workers(cluster, client, tmp_path):
    """The URDF a study brings to a worker is read from a scratch folder that goes."""
    scratch = tmp_path / "worker-tmp"
    scratch.mkdir()
    out = tmp_path / "s.csv"
    # The workers' scratch goes to a folder of this test's alone (nothing else writes there).
    previous = client.run(_set_tempdir, str(scratch))
    try:
        argv = ["study", BOOM, "--grid", "paper", "--sensors", "-o", str(out)]
        assert main([*argv, "--scheduler", cluster.scheduler_address]) == 0
        argv = ["study", BOOM, "--random", "3000", "-o", str(out)]
        assert main([*argv, "--scheduler", cluster.scheduler_address]) == 0
    finally:
        for worker, folder in previous.items():
            client.run(_set_tempdir, folder, workers=[worker])
    assert out.exists()
    assert list(scratch.iterdir()) == []


def test_a_client_that_never_starts_is_refused_by_the_deadline_and_dropped(monkeypatch):
    """A client whose start hangs: refused past the deadline; made later, it is closed."""
    import boomkit.cluster as cluster_module

    release, dropped = threading.Event(), threading.Event()

    class Made:
        def nthreads(self):
            return {"tcp://127.0.0.1:1": 1}

    made = Made()

    def hanging(distributed, address, timeout):
        release.wait(PATIENCE)  # until the test has its refusal
        return made

    monkeypatch.setattr(cluster_module, "CONNECT_TIMEOUT", 0.2)
    monkeypatch.setattr(cluster_module, "probe", lambda address, deadline: None)
    monkeypatch.setattr(cluster_module, "_new_client", hanging)
    monkeypatch.setattr(
        cluster_module, "_drop", lambda client: dropped.set() if client is made else None
    )
    with pytest.raises(SchedulerError, match="did not take a client within"):
        connect("tcp://127.0.0.1:8786")
    release.set()
    # The attempt's own thread closes what it made after the caller gave up on it.
    assert dropped.wait(PATIENCE)
