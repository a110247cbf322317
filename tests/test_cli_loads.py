"""Load options on the command line: scoped terms, point loads, every command, bad values."""

from __future__ import annotations

import json

import numpy as np
import pytest
from conftest import BOOM_URDF
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import boomkit
from boomkit.cli import main
from boomkit.loads import LineMass, PointMass, Site

BOOM = str(BOOM_URDF)


def test_pose_with_scoped_line_mass_and_point_mass_lists_the_terms(capsys):
    """``pose … --line-mass 29.5@boom2 --point-mass 350@boom3:1.0 --json`` is the Python case."""
    code = main(
        ["pose", BOOM, "--q", "0", "5", "-5", "35", "--line-mass", "29.5@boom2",
         "--point-mass", "350@boom3:1.0", "--json"]
    )  # fmt: skip
    data = json.loads(capsys.readouterr().out)
    assert code == 0
    assert data["load"]["terms"] == [
        {"kind": "line_mass", "per_length": 29.5, "links": ["boom2"]},
        {"kind": "point_mass", "mass": 350.0, "at": {"link": "boom3", "fraction": 1.0}},
    ]
    boom = boomkit.load(BOOM_URDF)
    load = boomkit.Load(LineMass(29.5, ("boom2",)), PointMass(350.0, Site("boom3", 1.0)))
    state = boom.pose(np.radians([0, 5, -5, 35]), load=load)
    assert data["deviation"] == pytest.approx(state.deviation, rel=1e-12)


def test_pose_prints_every_term_of_its_load_case(capsys):
    """The table's load line names wind, the tip force and scoped terms, not only masses."""
    assert main(
        ["pose", BOOM, "--q", "0", "5", "-5", "35", "--wind-pressure", "250",
         "--tip-force", "0", "0", "-100", "--point-force", "0", "50", "0@boom2:0.5"]
    ) == 0  # fmt: skip
    first = capsys.readouterr().out.splitlines()[0]
    for words in ("wind 250 Pa", "tip force (0, 0, -100) N", "point force (0, 50, 0) N at boom2"):
        assert words in first


def test_a_study_writes_the_columns_of_its_terms(tmp_path, capsys):
    """A study with a scoped line mass and a point mass carries both as columns, with values."""
    out = tmp_path / "s.csv"
    assert main(
        ["study", BOOM, "--grid", "j1=10|50", "--method", "none", "--density", "7000", "9000",
         "--line-mass", "29.5@boom2", "--point-mass", "350@boom3:1", "-o", str(out)]
    ) == 0  # fmt: skip
    header, data = boomkit.study.read_csv(out)
    assert header[:4] == ["pose", "density_kg_m3", "payload_kg", "line_mass_kg_m"]
    assert "line_mass@boom2_kg_m" in header and "point_mass@boom3:1_kg" in header
    assert set(data[:, header.index("line_mass@boom2_kg_m")]) == {29.5}
    assert sorted(set(data[:, header.index("density_kg_m3")])) == [7000.0, 9000.0]


def test_calibrate_refuses_readings_taken_under_a_tip_force(tmp_path, capsys):
    """Readings taken under a tip force are not fitted as a case without: the column is named."""
    study = tmp_path / "pulled.csv"
    assert main(
        ["study", BOOM, "--grid", "j1=10:80:70,j2=-150:-30:120,j3=-49|35", "--sensors",
         "--method", "none", "--tip-force", "0", "0", "-500", "-o", str(study)]
    ) == 0  # fmt: skip
    capsys.readouterr()
    out = tmp_path / "o.urdf"
    assert main(["calibrate", BOOM, "--inclinometers", str(study), "-o", str(out)]) == 2
    err = capsys.readouterr().err
    assert "tip_force_z_N -500" in err and "--tip-force" in err and not out.exists()


@pytest.mark.parametrize(
    ("option", "message"),
    [
        (["--point-mass", "350@turret:0.5"], "not a flexible link"),
        (["--point-mass", "350"], "say where it acts"),
        (["--line-mass", "29.5@boom9"], "not a flexible link"),
        (["--point-force", "1", "2", "x@boom2:0.5"], "not a number"),
        (["--point-mass", "350@boom2:1.5"], "from 0 to 1"),
    ],
)
def test_bad_load_options_give_one_line_and_status_2(option, message, capsys):
    """A wrong load value is refused in one line on stderr with status 2 and nothing on stdout."""
    code = main(["pose", BOOM, "--q", "0", "5", "-5", "35", *option])
    captured = capsys.readouterr()
    assert code == 2 and captured.out == ""
    assert message in captured.err and len(captured.err.strip().splitlines()) == 1


@settings(
    max_examples=60, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture]
)
@given(
    flag=st.sampled_from(["--line-mass", "--point-mass", "--density", "--wind-pressure"]),
    value=st.text(alphabet="0123456789.e-@:,boom123turetx ", min_size=1, max_size=20),
)
def test_any_load_value_is_a_result_or_a_one_line_refusal(flag, value, capsys):
    """Whatever a load option is given, pose answers (status 0) or refuses in one line (2)."""
    if value.startswith("-"):
        value = " " + value  # argparse would take it for an option
    code = main(["pose", BOOM, "--q", "0", "5", "-5", "35", flag, value, "--json"])
    captured = capsys.readouterr()
    assert code in (0, 2)
    if code == 2:
        assert captured.out == "" and len(captured.err.strip().splitlines()) == 1
        assert "Traceback" not in captured.err
    else:
        assert json.loads(captured.out)["deviation"] >= 0
