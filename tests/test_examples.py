"""The scripts of examples/ run, print sane figures, and the manual shows them from the run."""

from __future__ import annotations

import os
import re
import subprocess
import sys
import time

import pytest
from conftest import ROOT

EXAMPLES = ROOT / "examples"
NAMES = sorted(p.stem for p in EXAMPLES.glob("*.py"))


def _run(name: str, *args: str) -> str:
    """What ``python examples/NAME.py ARGS`` prints at the repository's root (exit 0)."""
    env = dict(
        os.environ,
        PYTHONPATH=os.pathsep.join(filter(None, [str(ROOT), os.environ.get("PYTHONPATH")])),
    )
    done = subprocess.run(
        [sys.executable, str(EXAMPLES / f"{name}.py"), *args], cwd=ROOT, env=env,
        capture_output=True, text=True, timeout=300, check=False,
    )  # fmt: skip
    assert done.returncode == 0, done.stderr
    assert done.stderr == "", done.stderr
    return done.stdout


def _mm(text: str, before: str) -> float:
    """The number of millimetres (or µm) printed after ``before``."""
    match = re.search(re.escape(before) + r"\s*(-?[\d.]+) (?:mm|µm)", text)
    assert match, (before, text)
    return float(match.group(1))


def test_the_examples_are_the_ones_checked():
    """Every script of examples/ has its checks below."""
    assert set(NAMES) == {"pose", "study_dataframe", "compensation_loop", "reach_and_path",
                          "custom_boom", "control_loop"}  # fmt: skip


def test_pose():
    """The 24 m boom with a 200 kg hose sags more than under its own weight (179.1 mm)."""
    out = _run("pose")
    deviation = _mm(out, "deviation:")
    assert 179.1 < deviation < 400
    sags = [float(v) for v in re.findall(r"own tip deflection\s+([\d.]+) mm down", out)]
    assert len(sags) == 3 and all(s > 0 for s in sags)
    assert "gravity torques [kN·m]: 0.0," in out  # the slew holds nothing against gravity


def test_study_dataframe():
    """The paper's grid: the paper's method leaves about a fifth, exact compensation nothing."""
    out = _run("study_dataframe")
    assert out.startswith("216 poses")
    largest = _mm(out, "largest deviation")
    paper = _mm(out, "paper's method leaves")
    exact = _mm(out, "exact compensation leaves")
    assert 179.1 <= largest < 250
    assert 0.15 < paper / largest < 0.3
    assert exact < 1.0  # µm
    assert "deviation_mm" in out


def test_compensation_loop():
    """Each cycle's exact command meets the target; the paper's leaves 15–30 %."""
    out = _run("compensation_loop")
    rows = [line.split() for line in out.splitlines()[1:]]
    assert len(rows) == 7
    for row in rows:
        deviation, paper, exact = (float(v) for v in row[1:4])
        assert deviation > 100 and 0.15 < paper / deviation < 0.3 and exact < 1e-3


def test_control_loop():
    """The latency table: both booms and both compensators, every command converged.

    The figures are timings, so only their form is checked (never their size), and that
    boomkit's own memory did not grow over the calls (the bytes it held after them).
    """
    out = _run("control_loop", "--steps", "40")
    lines = out.splitlines()
    head = next(k for k, line in enumerate(lines) if line.startswith("boom "))
    assert lines[head].split()[:5] == ["boom", "compensator", "p50", "µs", "p99"]
    assert "retained B/call" in lines[head] and "peak B/call" in lines[head]
    rows = [line.split() for line in lines[head + 1 : head + 5]]
    assert [(r[0] + r[1], r[2]) for r in rows] == [
        ("24m", "joints"), ("24m", "target"), ("52m", "joints"), ("52m", "target"),
    ]  # fmt: skip
    for row in rows:
        p50, p99, most = (float(v) for v in row[3:6])
        assert 0 < p50 <= p99 <= most
        assert [float(v) > 0 for v in row[6:9]] == [True] * 3  # the ratios to the anchor
        assert row[11] == "40/40"  # every command converged
        assert float(row[13].replace(",", "")) < 2048  # boomkit holds no more after the calls
        if row[2] == "joints":
            assert int(row[10]) <= 2  # Newton steps a call along the smooth path
    assert re.search(r"rigid-statics call .*: 24 m [\d.]+ µs, 52 m [\d.]+ µs", out)
    assert "first call (cold start)" in out


def test_reach_and_path():
    """The bent endpoint meets the target and the path; the rigid IK misses by ~0.1 m."""
    out = _run("reach_and_path")
    assert _mm(out, "misses the target by") < 1e-3
    assert 50 < _mm(out, "would miss by") < 300
    assert "stopped: no" in out
    assert _mm(out, "worst miss along it") < 1e-3
    samples = int(re.search(r"path: (\d+) samples", out).group(1))
    assert samples > 100


def test_custom_boom(tmp_path):
    """The tutorial's boom: the script's figures are those of the boom the spec makes."""
    import numpy as np

    import boomkit

    out = _run("custom_boom")
    spec = boomkit.read_spec(EXAMPLES / "my_boom.toml")
    boom = boomkit.make_urdf(spec, tmp_path / "my_boom.urdf")
    assert out.startswith(f"{spec.name}: 4 joints, links boom1, boom2, boom3")
    mass = float(re.search(r"total mass ([\d.]+) kg", out).group(1))
    assert mass == pytest.approx(boom.total_mass, abs=0.05)
    sag = _mm(out, "extended and horizontal: sags")
    assert 100 < sag < 300
    assert sag == pytest.approx(boom.pose(np.zeros(4)).deviation * 1000, abs=0.05)
    assert 0 < _mm(out, "with concrete: deviation") < sag + 100


@pytest.mark.parametrize("name", NAMES)
def test_the_manual_shows_the_example_and_its_run(name):
    """docs/examples.md includes each script and its output from the run, not a copy."""
    page = (ROOT / "docs" / "examples.md").read_text(encoding="utf-8")
    assert f'--8<-- "{name}.py"' in page
    assert f'--8<-- "{name}.txt"' in page


def test_a_paced_control_loop_sleeps_to_its_ticks_and_reports_the_calls():
    """Paced, the loop's calls start on 1 ms ticks; the row has the unpaced row's form."""
    sys.path.insert(0, str(EXAMPLES))
    try:
        import control_loop
    finally:
        sys.path.remove(str(EXAMPLES))
    import boomkit

    urdf, centre, amplitude = control_loop.BOOMS["24 m"]
    boom = boomkit.load(ROOT / urdf)
    starts = []
    comp = boom.compensator(load=control_loop.CONCRETE)

    def call(q):
        starts.append(time.perf_counter_ns())
        return comp(q)

    before = time.perf_counter_ns()
    row = control_loop.run_loop(call, control_loop.joint_path(centre, amplitude, 20), paced=True)
    assert row["calls"] == 20 and row["converged"] == 20
    assert 0 < row["p50_us"] <= row["p99_us"] <= row["max_us"]
    # Call k waits for its tick, k + 1 periods after the loop began (or later, never sooner).
    period = 1e9 / control_loop.RATE
    assert all(t - before >= (k + 1) * period for k, t in enumerate(starts))
