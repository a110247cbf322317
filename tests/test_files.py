"""Writing results: inputs never overwritten, files whole or untouched, strict JSON."""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import pytest
from checks import FillsUp
from checks import run_cli as _run
from conftest import BOOM_URDF, ROOT

from boomkit.errors import BoomkitError
from boomkit.files import refuse_overwriting_input, to_json, write_atomically

BOOM = str(BOOM_URDF)


def test_study_refuses_to_write_over_its_own_urdf(tmp_path, capsys):
    """`study … -o` naming the input URDF (by another path, a link) exits 2 and leaves it whole."""
    urdf = tmp_path / "boom.urdf"
    shutil.copy(BOOM, urdf)
    alias = tmp_path / "alias.urdf"
    alias.hardlink_to(urdf)
    before = urdf.read_bytes()
    code, out, err = _run(capsys, "study", str(urdf), "--grid", "j1=0:90:45", "-o", str(alias))
    assert code == 2 and out == "" and err.count("\n") == 1 and "would destroy the input" in err
    assert urdf.read_bytes() == before


def test_make_urdf_refuses_to_write_over_its_spec(tmp_path, capsys):
    """`make-urdf spec -o spec` exits 2 and the spec is untouched."""
    spec = tmp_path / "spec.toml"
    shutil.copy(ROOT / "urdf" / "specs" / "boom_36m_4r.toml", spec)
    before = spec.read_bytes()
    code, _, err = _run(capsys, "make-urdf", str(spec), "-o", str(spec))
    assert code == 2 and "would destroy the input" in err and spec.read_bytes() == before


def test_calibrate_refuses_to_write_over_its_measurements(tmp_path, capsys):
    """`calibrate urdf m.csv -o m.csv` exits 2 and the measurements are untouched."""
    csv = tmp_path / "m.csv"
    csv.write_text("slew,j1,j2,j3,dx,dy,dz\n0,5,-5,35,0.04,0,-0.17\n")
    before = csv.read_bytes()
    code, _, err = _run(capsys, "calibrate", BOOM, str(csv), "-o", str(csv))
    assert code == 2 and "would destroy the input" in err and csv.read_bytes() == before


def test_atomic_write_replaces_whole_and_keeps_the_mode(tmp_path):
    """A regular file is replaced in one step; no temporary file is left; the mode stays."""
    path = tmp_path / "out.txt"
    path.write_text("old")
    path.chmod(0o640)
    write_atomically(path, "new")
    assert path.read_text() == "new" and (path.stat().st_mode & 0o777) == 0o640
    assert [p.name for p in tmp_path.iterdir()] == ["out.txt"]


def test_atomic_write_into_a_missing_folder_says_so_and_writes_nothing(tmp_path):
    """An unwritable target is one BoomkitError; nothing appears."""
    with pytest.raises(BoomkitError, match="cannot write the file"):
        write_atomically(tmp_path / "no" / "such" / "out.txt", "x")
    assert list(tmp_path.iterdir()) == []


def test_a_full_device_is_a_one_line_error():
    """Writing to /dev/full (a device: written in place, never renamed over) fails cleanly."""
    with pytest.raises(BoomkitError, match="No space left on device"):
        write_atomically("/dev/full", "x" * 100_000)


def test_json_has_no_infinity(capsys, write_urdf):
    """`info --json` writes a continuous joint's range and EI="inf" as null (strict JSON)."""
    urdf = write_urdf(
        """
  <link name="base"/>
  <joint name="spin" type="continuous"><parent link="base"/><child link="arm"/>
    <axis xyz="0 0 1"/></joint>
  <link name="arm"><inertial><origin xyz="1 0 0"/><mass value="3"/>
    <inertia ixx="1" ixy="0" ixz="0" iyy="1" iyz="0" izz="1"/></inertial>
    <beam EI="inf" EI_lateral="2e5"/></link>
  <joint name="tip_joint" type="fixed"><parent link="arm"/><child link="tip"/>
    <origin xyz="2 0 0"/></joint>
  <link name="tip"/>
"""
    )
    code, out, _ = _run(capsys, "info", str(urdf), "--json")

    def refuse(constant):
        raise ValueError(constant)

    assert code == 0
    data = json.loads(out, parse_constant=refuse)
    assert data["joints"][0]["lower"] is None and data["links"][1]["beam"]["EI"] is None
    assert json.loads(to_json({"a": float("inf"), "b": [float("nan"), 1.0]})) == {
        "a": None,
        "b": [None, 1.0],
    }


def test_output_that_is_no_input_passes(tmp_path):
    """A new output file, or one that is a different file, is fine."""
    refuse_overwriting_input(tmp_path / "new.csv", BOOM)
    other = tmp_path / "other.csv"
    other.write_text("x")
    refuse_overwriting_input(other, BOOM, None)


def test_a_study_on_a_full_disk_keeps_whole_rows(tmp_path, boom):
    """When the disk fills, the CSV is cut back to whole rows and the error says how many."""
    import numpy as np

    from boomkit.study import Study, StudyWriteError, run_study

    path = tmp_path / "s.csv"
    out = FillsUp(path, room=20_000)
    poses = np.radians([[0, 10 + k, -20, 10] for k in range(300)])
    with pytest.raises(StudyWriteError, match=r"it holds the header and (\d+) whole row") as info:
        run_study(Study(urdf=BOOM), poses, out, chunk=25)
    out.file.close()
    kept = int(info.value.args[0].split("header and ")[1].split(" ")[0])
    lines = path.read_text().splitlines()
    assert path.read_text().endswith("\n") and 0 < kept < 300
    assert len(lines) == kept + 1 and all(
        len(line.split(",")) == len(lines[0].split(",")) for line in lines
    )


def test_writing_to_a_full_device_is_one_line(capsys):
    """`pose > /dev/full` and `study -o /dev/full`: one line, status 2, no traceback."""
    import subprocess
    import sys

    for argv in (
        ["pose", BOOM, "--q", "0", "5", "-5", "35"],
        ["study", BOOM, "--grid", "j1=0:90:45", "-o", "/dev/full"],
    ):
        with Path("/dev/full").open("w") as full:
            done = subprocess.run(
                [sys.executable, "-m", "boomkit.cli", *argv],
                stdout=full,
                stderr=subprocess.PIPE,
                text=True,
                timeout=60,
            )
        assert done.returncode == 2 and done.stderr.count("\n") == 1, done.stderr
        assert "No space left on device" in done.stderr


def test_a_scratch_file_has_no_name_until_it_is_placed(tmp_path):
    """On Linux the scratch is unnamed (O_TMPFILE) while written: a kill leaves nothing."""
    from boomkit.files import ScratchFile

    target = tmp_path / "out.bin"
    scratch = ScratchFile(target)
    scratch.file.write(b"data")
    assert list(tmp_path.iterdir()) == []  # nothing to leave behind, however the process ends
    scratch.place()
    assert [p.name for p in tmp_path.iterdir()] == ["out.bin"] and target.read_bytes() == b"data"
    dropped = ScratchFile(target)
    dropped.file.write(b"other")
    dropped.drop()
    assert [p.name for p in tmp_path.iterdir()] == ["out.bin"] and target.read_bytes() == b"data"


def test_without_o_tmpfile_a_scratch_file_is_a_hidden_file_dropped_whole(tmp_path, monkeypatch):
    """Where O_TMPFILE is missing, the scratch is a hidden file beside the target."""
    import os

    from boomkit.files import ScratchFile

    monkeypatch.delattr(os, "O_TMPFILE", raising=False)
    target = tmp_path / "out.bin"
    scratch = ScratchFile(target)
    assert [p.name for p in tmp_path.iterdir()] == [scratch.name.name]
    assert scratch.name.name.startswith(".out.bin.")
    scratch.drop()
    assert list(tmp_path.iterdir()) == []
    write_atomically(target, "whole")
    assert [p.name for p in tmp_path.iterdir()] == ["out.bin"] and target.read_text() == "whole"


def test_a_stream_written_as_it_comes_appears_whole_or_not_at_all(tmp_path):
    """atomic_stream: published at the end; on an error or discarded, the old file stays."""
    from boomkit.files import atomic_stream

    out = tmp_path / "t.csv"
    out.write_text("old\n")
    with pytest.raises(BoomkitError, match="refused on the way"), atomic_stream(out) as s:
        s.write("a,b\n1,2\n")
        raise BoomkitError("refused on the way")
    assert out.read_text() == "old\n" and sorted(tmp_path.iterdir()) == [out]
    with pytest.raises(KeyboardInterrupt), atomic_stream(out) as s:
        s.write("a,b\n")
        raise KeyboardInterrupt
    assert out.read_text() == "old\n" and sorted(tmp_path.iterdir()) == [out]
    with atomic_stream(out) as s:
        s.write("a,b\n")
        s.discard()
    assert out.read_text() == "old\n" and sorted(tmp_path.iterdir()) == [out]
    with atomic_stream(out) as s:
        s.write("a,b\n")
        s.write("1,2\n")
    assert out.read_text() == "a,b\n1,2\n" and sorted(tmp_path.iterdir()) == [out]


class _Stop(Exception):
    """What the test's SIGTERM handler raises (as the command line raises KeyboardInterrupt)."""


@pytest.fixture
def sigterm_stops():
    """SIGTERM raises _Stop in the main thread for the test, as the CLI's handler does."""
    import signal

    def stop(signum, frame):
        raise _Stop

    previous = signal.signal(signal.SIGTERM, stop)
    try:
        yield
    finally:
        signal.signal(signal.SIGTERM, previous)


def test_a_signal_while_the_scratch_folder_is_removed_still_removes_it(
    tmp_path, monkeypatch, sigterm_stops
):
    """SIGTERM inside the removal is held until the folder is gone, then raised."""
    import signal
    import tempfile

    from boomkit.files import scratch_folder

    real = tempfile.TemporaryDirectory._rmtree

    def interrupted(cls, name, **kwargs):
        signal.raise_signal(signal.SIGTERM)  # lands in the middle of the removal
        real(name, **kwargs)

    monkeypatch.setattr(tempfile.TemporaryDirectory, "_rmtree", classmethod(interrupted))
    with pytest.raises(_Stop):
        with scratch_folder("boomkit-test-", tmp_path) as folder:
            (folder / "x").write_text("x")
    assert list(tmp_path.iterdir()) == []


def test_a_signal_while_the_scratch_folder_is_made_leaves_nothing(
    tmp_path, monkeypatch, sigterm_stops
):
    """SIGTERM inside the making is held until the removal is arranged: nothing stays."""
    import gc
    import signal
    import tempfile

    from boomkit.files import scratch_folder

    real = tempfile.mkdtemp

    def interrupted(*args, **kwargs):
        made = real(*args, **kwargs)
        signal.raise_signal(signal.SIGTERM)  # after the folder exists, before its removal is
        return made

    monkeypatch.setattr(tempfile, "mkdtemp", interrupted)
    reached = []
    try:
        with scratch_folder("boomkit-test-", tmp_path):
            reached.append(True)
    except _Stop:
        pass
    else:
        raise AssertionError("the held SIGTERM was not raised")
    gc.collect()  # the half-made folder's own finalizer removes it
    assert reached == [] and list(tmp_path.iterdir()) == []
