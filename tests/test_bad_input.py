"""Hostile and careless input: refused in one line, or read correctly — never a wrong number."""

from __future__ import annotations

import shutil
import signal

import pytest
from checks import run_cli as _run
from conftest import BOOM_URDF, DATA
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from processes import BOOMKIT, HANDLER_IN_PLACE, IMPORTS_DONE, Command, said

import boomkit
from boomkit.cli import main
from boomkit.numbers import decimal

BOOM = str(BOOM_URDF)


def _copy(tmp_path, old: str, new: str):
    path = tmp_path / "boom.urdf"
    text = BOOM_URDF.read_text()
    assert old in text
    path.write_text(text.replace(old, new, 1))
    return path


@pytest.mark.parametrize(
    ("old", "new", "message"),
    [
        ('EI="2.28e+08"', 'EI="2_28e8"', "EI='2_28e8' is not a number"),
        ('mass value="1537.1888"', 'mass value="-1537"', "link 'boom1': <inertial> has mass -1537"),
        ('mass value="1537.1888"', 'mass value="nan"', "expected 1 finite number"),
        ('mass value="1537.1888"', 'mass value="inf"', "expected 1 finite number"),
        ('ixx="66.6115"', 'ixx="-66.6115"', "negative principal moment"),
        ('ixx="66.6115"', 'ixx="66611.5"', "break the triangle inequality"),
    ],
)
def test_impossible_urdf_values_are_refused_naming_the_link(tmp_path, capsys, old, new, message):
    """Underscored numbers, negative or NaN masses, impossible inertias: one line, status 2."""
    code, out, err = _run(
        capsys, "pose", str(_copy(tmp_path, old, new)), "--q", "0", "5", "-5", "35"
    )
    assert code == 2 and out == "" and err.count("\n") == 1 and message in err, err


def test_urdfdom_says_nothing_of_its_own(tmp_path, capfd):
    """A URDF Pinocchio cannot parse gives boomkit's one line, not urdfdom's 'Error' lines."""
    path = _copy(tmp_path, '<child link="boom1"/>', '<child link="nowhere"/>')
    assert main(["info", str(path)]) == 2
    err = capfd.readouterr().err
    assert err.count("\n") == 1 and err.startswith("boomkit: error:"), err


def test_a_byte_order_mark_is_fine_and_other_encodings_are_named(tmp_path, capsys):
    """A UTF-8 BOM (as spreadsheets write) is read; Latin-1 bytes get one line saying so."""
    beams = tmp_path / "beams.toml"
    beams.write_bytes(b"\xef\xbb\xbf" + (DATA / "ur5_beams.toml").read_bytes())
    assert "upper_arm_link" in {spec for spec in boomkit.model.read_side_file(beams)}
    latin = tmp_path / "latin.toml"
    latin.write_bytes(b"# r\xe9glage\n[boom1]\nEI = 1e8\n")
    code, _, err = _run(capsys, "info", BOOM, "--beams", str(latin))
    assert code == 2 and "is not UTF-8 text (byte 0xe9" in err and err.count("\n") == 1


def test_a_device_is_no_side_file(capsys):
    """`--beams /dev/zero` is refused at once, not read forever."""
    code, _, err = _run(capsys, "info", BOOM, "--beams", "/dev/zero")
    assert code == 2 and "not a regular file" in err


def test_mimic_joints_are_said_not_ignored(robots_dir, capsys):
    """The Panda's mimicking finger joint draws a warning: boomkit takes q as independent."""
    code, _, err = _run(capsys, "info", str(robots_dir / "panda_description/urdf/panda.urdf"))
    assert code == 0 and "panda_finger_joint2 mimic another joint" in err


def test_duplicate_measurement_columns_are_refused(tmp_path, capsys):
    """A calibration CSV with a column twice is refused, not read with the last one."""
    csv = tmp_path / "m.csv"
    csv.write_text("slew,j1,j2,j3,dx,dy,dz,dz\n0,5,-5,35,0.04,0,-0.17,-0.2\n")
    code, _, err = _run(capsys, "calibrate", BOOM, str(csv), "-o", str(tmp_path / "o.urdf"))
    assert code == 2 and "dz appear more than once" in err
    assert not (tmp_path / "o.urdf").exists()


def test_negative_numbers_in_e_notation_are_values(capsys):
    """`--tip-force 0 0 -1e3` is a downward force, not an unknown option."""
    code, out, _ = _run(
        capsys, "pose", BOOM, "--q", "0", "5", "-5", "35", "--tip-force", "0", "0", "-1e3", "--json"
    )
    assert code == 0 and '"tip_force": [\n      0.0,\n      0.0,\n      -1000.0' in out


NUMBER_TEXT = st.one_of(
    st.floats(allow_nan=False, allow_infinity=False).map(repr),
    st.text(alphabet="0123456789_.eE+-x ", max_size=8),
)


@settings(max_examples=300, deadline=None)
@given(NUMBER_TEXT)
def test_decimal_takes_decimal_notation_only(text):
    """decimal() agrees with float() on decimal notation and refuses everything else."""
    decimal_like = "_" not in text and "x" not in text
    try:
        expected = float(text) if decimal_like else None
    except ValueError:
        expected = None
    if expected is None:
        with pytest.raises(ValueError):
            decimal(text)
    else:
        assert decimal(text) == expected


@settings(
    max_examples=60, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture]
)
@given(st.lists(NUMBER_TEXT, min_size=1, max_size=5))
def test_pose_gives_a_result_or_one_line(capsys, values):
    """Any --q values: a result (status 0) or one line with status 2, never a traceback."""
    try:
        code = main(["pose", BOOM, "--q", *values, "--json"])
    except SystemExit as exc:  # argparse exits for usage errors
        code = exc.code
    captured = capsys.readouterr()
    assert code in (0, 2)
    if code == 2:
        assert captured.err.count("\n") == 1 and captured.err.startswith("boomkit"), captured.err


def test_the_bundled_side_file_copy_still_loads(tmp_path):
    """A side file copied byte for byte loads as before (the reader changed, not the data)."""
    copy = tmp_path / "b.toml"
    shutil.copy(DATA / "ur5_beams.toml", copy)
    assert set(boomkit.model.read_side_file(copy)) == {"upper_arm_link", "forearm_link"}


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (
            ["pose", BOOM, "--q", "0", "5", "-5", "35", "--tip-force", "1e300", "0", "0"],
            "beyond any boom",
        ),
        (["pose", BOOM, "--q", "0", "5", "-5", "35", "--density", "1e308"], "beyond any boom"),
        (["pose", BOOM, "--q", "0", "5", "-5", "35", "--payload", "1e308"], "beyond any boom"),
        (["study", BOOM, "--grid", "j1=0:90:1e-9"], "makes 9e+10 poses"),
        (["study", BOOM, "--random", "100000000"], "more than the 20,000,000 taken"),
        (["study", BOOM, "--random", "10", "--seed", "-1"], "invalid seed: '-1'"),
        (["study", BOOM, "--grid", ""], "no joint given"),
        (
            [
                "sensors",
                BOOM,
                "--q",
                "0",
                "5",
                "-5",
                "35",
                "--noise-deg",
                "0.01",
                "--trials",
                "1000000000",
            ],
            "--trials must be between 1 and 100,000",
        ),
        (
            ["study", BOOM, "--grid", "j1=0:90:45", "-o", "/dev/null", "--plots", "pl"],
            "is not a regular file",
        ),
    ],
)
def test_runaway_and_absurd_requests_are_refused_first(capsys, argv, message):
    """Work beyond the documented bounds, absurd loads: one line, status 2, before any work."""
    code, out, err = _run(capsys, *argv)
    assert code == 2 and out == "" and err.count("\n") == 1 and message in err, err


def test_plots_into_a_file_are_refused_and_jobs_are_capped(tmp_path, capsys):
    """--plots naming a file is refused; --jobs beyond the CPUs is capped with a note."""
    afile = tmp_path / "f.txt"
    afile.write_text("x")
    code, _, err = _run(capsys, "study", BOOM, "--grid", "j1=0:90:45", "--plots", str(afile))
    assert code == 2 and "is a file; give a folder" in err
    out = tmp_path / "j.csv"
    code, _, err = _run(capsys, "study", BOOM, "--random", "4", "--jobs", "999", "-o", str(out))
    assert code == 0 and "capped at the" in err and len(out.read_text().splitlines()) == 5


def test_a_load_of_the_wrong_type_is_a_load_error():
    """Load(payload='5') is a LoadError naming the field, not a TypeError deep inside."""
    with pytest.raises(boomkit.LoadError, match="payload must be a number"):
        boomkit.Load(payload="5")  # type: ignore[arg-type]


def test_tiny_and_unit_slipped_stiffnesses(tmp_path, capsys):
    """EI="1e-320" is refused as no beam's; EI="1" (N·mm² meant?) as a 9,681 km sag."""
    code, _, err = _run(
        capsys,
        "pose",
        str(_copy(tmp_path, 'EI="2.28e+08"', 'EI="1e-320"')),
        "--q",
        "0",
        "5",
        "-5",
        "35",
    )
    assert code == 2 and "must be a positive number of at least 1e-12" in err
    code, _, err = _run(
        capsys, "pose", str(_copy(tmp_path, 'EI="2.28e+08"', 'EI="1"')), "--q", "0", "5", "-5", "35"
    )
    assert code == 2 and "likelier a unit slip" in err and err.count("\n") == 1


@pytest.mark.parametrize(
    ("old", "new", "message"),
    [
        ("E = 2.06e11", "E = 210", "GPa or MPa where Pa is meant?"),
        ('name = "boom_36m_4r"', 'name = "a&b<"', "is not a name"),
    ],
)
def test_spec_unit_slips_and_unsafe_names_are_refused(tmp_path, capsys, old, new, message):
    """A modulus in GPa, or a name that would break the XML: refused, nothing written."""
    from conftest import ROOT

    text = (ROOT / "urdf" / "specs" / "boom_36m_4r.toml").read_text()
    assert old in text
    spec = tmp_path / "s.toml"
    spec.write_text(text.replace(old, new, 1))
    out = tmp_path / "o.urdf"
    code, _, err = _run(capsys, "make-urdf", str(spec), "-o", str(out))
    assert code == 2 and message in err and not out.exists(), err


def test_a_urdf_of_thousands_of_links_is_refused_not_crashed_on(tmp_path, capsys):
    """20,000 fixed links would crash Pinocchio's parser: refused with the count."""
    links = "".join(
        f'<link name="l{k}"/><joint name="f{k}" type="fixed"><parent link="l{k}"/>'
        f'<child link="l{k + 1}"/></joint>'
        for k in range(20_000)
    )
    path = tmp_path / "big.urdf"
    path.write_text(f'<robot name="big">{links}<link name="l20000"/></robot>')
    code, _, err = _run(capsys, "info", str(path))
    assert code == 2 and "40001 links and joints, more than the 4000 taken" in err


def test_a_huge_error_message_is_one_short_line(tmp_path, capsys):
    """A message quoting a megabyte of input is cut to one line of reasonable length."""
    path = tmp_path / "g.txt"
    code, _, err = _run(capsys, "study", BOOM, "--grid", "j1=" + "1|" * 300_000 + "x")
    assert code == 2 and err.count("\n") == 1 and len(err) < 700 and err.rstrip().endswith("(cut)")
    del path


#: A command that works for seconds (a Monte Carlo of 100,000 trials) after it starts: a
#: signal sent as it starts lands while it runs, not after it has ended.
LONG_COMMAND = ["sensors", BOOM, "--q", "0", "5", "-5", "35", "--noise-deg", "0.01",
                "--trials", "100000"]  # fmt: skip


def test_ctrl_c_is_one_line_and_status_130():
    """Ctrl-C after the imports, as a long Monte Carlo starts: 'interrupted', status 130."""
    with Command([*BOOMKIT, *LONG_COMMAND]) as proc:
        # Ctrl-C is a KeyboardInterrupt from this line on: caught by the entry point while
        # the arguments are parsed, by main's guard after (the Monte Carlo says nothing
        # while it runs, so there is no later point to wait for).
        proc.wait_for_line(IMPORTS_DONE)
        proc.send(signal.SIGINT)
        code = proc.finish()
        assert code == 130 and said(proc.text()) == ["boomkit: interrupted"], proc.text()
        assert proc.text("stdout") == ""


def test_a_urdf_of_hundreds_of_joints_is_refused(tmp_path, capsys):
    """300 flexible links would take gigabytes: refused with the bound."""
    parts = ['<link name="base"/>']
    parent = "base"
    for k in range(300):
        parts.append(
            f'<joint name="j{k}" type="revolute"><parent link="{parent}"/><child link="l{k}"/>'
            '<origin xyz="0.1 0 0"/><axis xyz="0 -1 0"/>'
            '<limit lower="-1" upper="1" effort="1" velocity="1"/></joint>'
            f'<link name="l{k}"><beam EI="1e6" tip="l{k}"/></link>'
        )
        parent = f"l{k}"
    path = tmp_path / "chain.urdf"
    path.write_text('<robot name="c">' + "".join(parts) + "</robot>")
    code, _, err = _run(capsys, "info", str(path))
    assert code == 2 and "300 moving joints, more than the 100 taken" in err


SPEC_TEXT = st.text(alphabet="jq0123456789=:|,.-e _x", max_size=24)


@settings(max_examples=300, deadline=None)
@given(SPEC_TEXT)
def test_grid_spec_gives_poses_or_a_grid_error(spec):
    """Any SPEC: a finite (n, 4) array of poses, or a BoomkitError — nothing else."""
    from boomkit.study import parse_grid

    boom = _BOOM[0]
    try:
        poses = parse_grid(spec, boom, max_poses=100_000)
    except boomkit.BoomkitError:
        return
    assert poses.ndim == 2 and poses.shape[1] == 4 and poses.size > 0
    assert bool((poses == poses).all())  # no NaN


_BOOM = [boomkit.load(BOOM_URDF)]


@settings(
    max_examples=200, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture]
)
@given(st.text(max_size=12))
def test_a_beam_property_is_a_positive_number_or_refused(tmp_path, value):
    """Whatever text stands in EI="…": the boom loads with that positive EI, or one error."""
    from xml.sax.saxutils import quoteattr

    path = tmp_path / "b.urdf"
    text = BOOM_URDF.read_text().replace('EI="2.28e+08"', f"EI={quoteattr(value)}", 1)
    path.write_text(text)
    try:
        boom = boomkit.load(path)
    except boomkit.BoomkitError as exc:
        assert "\n" not in str(exc)
        return
    ei = boom.flex_links[0].spec.EI
    assert ei == decimal(value) and ei >= 1e-12


def test_a_density_in_grams_per_cubic_centimetre_is_named(capsys):
    """--density 7.85 (g/cm³ meant) is refused as a unit slip, not computed as feathers."""
    code, _, err = _run(capsys, "pose", BOOM, "--q", "0", "5", "-5", "35", "--density", "7.85")
    assert code == 2 and "g/cm³ or t/m³ where kg/m³ is meant?" in err


def test_ctrl_c_while_the_command_starts_is_quiet():
    """Ctrl-C once the handler is in place, during the slow imports: one line, status 130."""
    with Command([*BOOMKIT, *LONG_COMMAND]) as proc:
        # Said before numpy and Pinocchio load: the signal lands during the imports
        # (or, sent late on a loaded machine, in the seconds of work after them, with
        # the same answer), never after the command has ended.
        proc.wait_for_line(HANDLER_IN_PLACE)
        proc.send(signal.SIGINT)
        code = proc.finish()
        assert code == 130 and said(proc.text()) == ["boomkit: interrupted"], proc.text()
        assert "Traceback" not in proc.text() and proc.text("stdout") == ""


@pytest.mark.parametrize(
    ("old", "new", "message"),
    [
        ('<child link="boom1"/>', '<child link="nowhere"/>', "child link 'nowhere' is not a link"),
        (
            '<joint name="j2" type="revolute">',
            '<joint name="j2" type="revolutee">',
            "type 'revolutee'",
        ),
        ('<parent link="boom2"/>', '<parent link="boom3"/>', "the joints form a loop"),
    ],
)
def test_a_broken_tree_names_the_element(tmp_path, capsys, old, new, message):
    """Where a parser says only 'not a valid URDF', boomkit names the joint and the link."""
    code, _, err = _run(capsys, "info", str(_copy(tmp_path, old, new)))
    assert code == 2 and message in err and err.count("\n") == 1, err


_SWEEP = ["--vary", "section.1.box.height=0.9|1.0", "--random", "5"]
_POSE = ["--q", "0", "5", "-5", "35"]


@pytest.mark.parametrize(
    ("argv", "option", "victim"),
    [
        (["view", "U", *_POSE, "--html", "U"], "--html", "U"),
        (["view", "U", *_POSE, "--png", "U"], "--png", "U"),
        (["view", "U", "--beams", "B", *_POSE, "--html", "B"], "--html", "B"),
        (["view", "U", "--path", "T", "--html", "T"], "--html", "T"),
        (["view", "U", "--path", "T", "--png", "L"], "--png", "T"),  # L: a link to T
        (["path", "U", "--waypoints", "W", "-o", "W"], "-o", "W"),
        (["path", "U", "--beams", "B", "--waypoints", "W", "-o", "B"], "-o", "B"),
        (["path", "U", "--waypoints", "W", "-o", "U"], "-o", "U"),
        (["study", "U", "--grid", "j1=0:90:45", "-o", "U"], "-o", "U"),
        (["study", "U", "--beams", "B", "--grid", "j1=0:90:45", "-o", "B"], "-o", "B"),
        (["sweep", "S", *_SWEEP, "-o", "S"], "-o", "S"),
        (["calibrate", "U", "M", "-o", "M"], "-o", "M"),
        (["calibrate", "U", "M", "-o", "U"], "-o", "U"),
        (["calibrate", "U", "--beams", "B", "M", "-o", "B"], "-o", "B"),
        (["calibrate", "U", "M", "--readings", "R", "-o", "R"], "-o", "R"),
        (["make-urdf", "S", "-o", "L"], "-o", "S"),
    ],
    ids=lambda value: "-".join(value) if isinstance(value, list) else None,
)
def test_no_output_option_overwrites_an_input(tmp_path, capsys, argv, option, victim):
    """Every output option of every command refuses an input file: one line, status 2."""
    from conftest import ROOT

    files = {
        "U": tmp_path / "boom.urdf",
        "B": tmp_path / "beams.toml",
        "T": tmp_path / "trajectory.csv",
        "W": tmp_path / "waypoints.csv",
        "S": tmp_path / "spec.toml",
        "M": tmp_path / "measured.csv",
        "R": tmp_path / "readings.csv",
    }
    shutil.copy(BOOM, files["U"])
    shutil.copy(ROOT / "urdf" / "specs" / "boom_36m_4r.toml", files["S"])
    files["B"].write_text("[boom1]\nEI = 2.28e8\nEI_lateral = 1.22e8\n")
    files["T"].write_text("s_m,x_m,y_m,z_m,slew_deg,j1_deg,j2_deg,j3_deg\n0,20,0,5,0,5,-5,35\n")
    files["W"].write_text("x,y,z\n18,0,6\n19,0,6\n")
    files["M"].write_text("slew,j1,j2,j3,dx,dy,dz\n0,5,-5,35,0.04,0,-0.17\n")
    files["R"].write_text("slew,j1,j2,j3,boom1_gamma1_deg\n0,5,-5,35,0.1\n")
    # L is another name (a hard link) for the victim: the same file, whatever the path.
    files["L"] = tmp_path / "alias"
    files["L"].hardlink_to(files[victim])
    before = {name: path.read_bytes() for name, path in files.items()}
    code, out, err = _run(capsys, *[str(files.get(a, a)) if a in files else a for a in argv])
    assert code == 2 and out == "" and err.count("\n") == 1, err
    assert f"error: {option} " in err and "would destroy the input" in err, err
    assert {name: path.read_bytes() for name, path in files.items()} == before
    assert sorted(p.name for p in tmp_path.iterdir()) == sorted(p.name for p in files.values())


@pytest.mark.parametrize(
    ("old", "new"),
    [
        ("length = 9.5", "length = 1e-9"),  # the loader refuses a span of zero length
        ("range_deg = [-5, 90]", "range_deg = [-5, inf]"),  # and an infinite joint limit
        ("web = 0.010, flange = 0.015", "web = 1e-9, flange = 1e-9"),  # the pose: a unit slip
    ],
)
def test_make_urdf_checks_everything_before_it_replaces_a_good_urdf(tmp_path, capsys, old, new):
    """A spec refused on loading its URDF back leaves the good URDF at -o byte for byte."""
    from conftest import ROOT

    text = (ROOT / "tests" / "data" / "legacy" / "boom_36m_4r_uniform.toml").read_text()
    assert old in text
    spec = tmp_path / "s.toml"
    spec.write_text(text.replace(old, new, 1))
    out = tmp_path / "good.urdf"
    shutil.copy(ROOT / "urdf" / "boom_36m_4r.urdf", out)
    before = out.read_bytes()
    code, stdout, err = _run(capsys, "make-urdf", str(spec), "-o", str(out))
    assert code == 2 and stdout == "" and err.count("\n") == 1, err
    assert out.read_bytes() == before
    assert "boomkit-check" not in err  # the message names the file asked for, not the scratch
    assert sorted(p.name for p in tmp_path.iterdir()) == ["good.urdf", "s.toml"]


NO_JOINTS = """<?xml version="1.0"?>
<robot name="lonely">
  <link name="base_link"><inertial><mass value="1"/>
    <inertia ixx="1" ixy="0" ixz="0" iyy="1" iyz="0" izz="1"/></inertial></link>
</robot>
"""


@pytest.mark.parametrize(
    ("argv", "message", "not_said"),
    [
        (["--from", "0", "100", "0", "0"], "give --from within the joint ranges", "allow-outside"),
        (["--frame", "base_link"], "frame 'base_link' is fixed to the base", "pitch"),
        (["--frame", "base_link", "--pitch", "10"], "is fixed to the base", "pitch"),
        (["--urdf-without-joints"], "has no moving joints", "reshape"),
    ],
)
def test_reach_refusals_give_the_right_advice(tmp_path, capsys, argv, message, not_said):
    """What reach refuses is said with advice reach can take, in one line, status 2."""
    urdf = BOOM
    if argv == ["--urdf-without-joints"]:
        urdf, argv = str(tmp_path / "lonely.urdf"), []
        (tmp_path / "lonely.urdf").write_text(NO_JOINTS)
    code, out, err = _run(capsys, "reach", urdf, "--target", "15", "0", "8", *argv)
    assert code == 2 and out == "" and err.count("\n") == 1 and message in err, err
    assert not_said not in err


def test_reach_to_a_frame_without_a_pitch_direction_needs_no_pitch(capsys):
    """The turret's frame sits on its joint's axis: fine without a pitch, no pitch line."""
    code, out, err = _run(capsys, "reach", BOOM, "--target", "0", "0", "0", "--frame", "turret")
    assert code == 0 and err == "" and "pitch" not in out, err
    code, out, err = _run(
        capsys, "reach", BOOM, "--target", "0", "0", "0", "--frame", "turret", "--pitch", "5"
    )
    assert code == 2 and "leave out the pitch" in err


_ROD = 'parent_xyz="1 0 -1" child_xyz="2 0 -0.4"'


@pytest.mark.parametrize(
    ("element", "message"),
    [
        (
            f'<cylinder joint="j9" {_ROD}/>',
            "<cylinder joint='j9'>: name a moving joint of the URDF (slew, j1, j2, j3)",
        ),
        (
            f'<cylinder joint="end_outlet_joint" {_ROD}/>',
            "name a moving joint of the URDF (slew, j1, j2, j3)",
        ),
        (
            f'<cylinder joint="j1" {_ROD} stiffness="-5"/>',
            "stiffness must be a positive finite number in N/m",
        ),
        (
            f'<cylinder joint="j1" {_ROD} stiffness="inf"/>',
            "stiffness must be a positive finite number in N/m",
        ),
        (
            '<cylinder joint="j1" parent_xyz="1 0 -1"/>',
            "<cylinder joint='j1'>: child_xyz is missing (its attachment in the child link's "
            "frame: x y z in metres)",
        ),
        (
            '<cylinder joint="j1" parent_xyz="1 0" child_xyz="2 0 -0.4"/>',
            "expected 3 finite number(s)",
        ),
        (
            '<cylinder joint="j1" parent_xyz="0 0 -1" child_xyz="0 0 -0.4"/>',
            "its attachments give no lever arm about the joint at zero joint angle",
        ),
        (
            '<cylinder joint="j1" parent_xyz="2 0 -0.4" child_xyz="2 0 -0.4"/>',
            "its attachments coincide at zero joint angle",
        ),
        (
            f'<cylinder joint="j1" {_ROD}/><cylinder joint="j1" {_ROD}/>',
            "joint 'j1' has two drives (<cylinder> twice)",
        ),
        (
            f'<cylinder joint="j1" {_ROD}/><compliance joint="j1" k="1e7"/>',
            "joint 'j1' has a <compliance> and a <cylinder>; a cylinder's compliance is its "
            "stiffness",
        ),
        (
            '<compliance joint="j2"/>',
            "<compliance joint='j2'>: k is missing (stiffness in N·m/rad)",
        ),
        ('<compliance joint="j2" k="0"/>', "k must be a positive finite number in N·m/rad"),
        ('<compliance joint="jx" k="1e7"/>', "<compliance joint='jx'>: name a moving joint"),
    ],
)
def test_bad_drives_are_refused_naming_the_element(tmp_path, capsys, element, message):
    """A <cylinder> or <compliance> that cannot be: one line naming it, status 2."""
    path = _copy(tmp_path, "</robot>", f"{element}\n</robot>")
    code, out, err = _run(capsys, "pose", str(path), "--q", "0", "5", "-5", "35")
    assert code == 2 and out == "" and err.count("\n") == 1 and message in err, err
    with pytest.raises(boomkit.BoomkitError, match="cylinder|compliance|drives"):
        boomkit.load(path)


def test_a_cylinder_at_dead_centre_is_refused_at_that_pose(tmp_path, capsys):
    """Where the rod end lines up with the base through the joint, no force holds it."""
    # Base under the joint, rod end on the span: at j1 = 90° the cylinder points along
    # the link (no lever arm); at 5° it holds the boom.
    path = _copy(
        tmp_path, "</robot>", '<cylinder joint="j1" parent_xyz="0 0 -1" child_xyz="1 0 0"/></robot>'
    )
    code, _, _ = _run(capsys, "pose", str(path), "--q", "0", "5", "-5", "35")
    assert code == 0
    code, out, err = _run(capsys, "pose", str(path), "--q", "0", "90", "-5", "35")
    assert code == 2 and out == "" and err.count("\n") == 1, err
    assert "the cylinder of joint 'j1' points through its joint at pose 0" in err


_SPEC = """
[slew]
height = 2.5
[[section]]
length = 8
material = { E = 2.06e11, density = 7850 }
box = { height = 0.8, width = 0.5, web = 0.01, flange = 0.012 }
cylinder = { base = [0.9, -1.3], rod = [2.2, -0.45], stiffness = 9e7 }
"""


@pytest.mark.parametrize(
    ("old", "new", "key", "message"),
    [
        ("height = 2.5", "height = -1", "slew.height", "must be ≥ 0"),
        ("height = 2.5", "height = 2500", "slew.height", "millimetres where metres are meant?"),
        ("stiffness = 9e7", "stiffness = 9e13", "section[1].cylinder.stiffness", "an oil column"),
        ("stiffness = 9e7", "stiffness = 0", "section[1].cylinder.stiffness", "must be > 0"),
        ("rod = [2.2, -0.45]", "rod = [2200, -450]", "section[1].cylinder.rod", "give 0–50 m"),
        ("rod = [2.2, -0.45]", "rod = [2.2]", "section[1].cylinder.rod", "must be [x, z] in me"),
        ("rod = [2.2, -0.45], ", "", "section[1].cylinder.rod", "must be [x, z] in metres"),
        ("base = [0.9, -1.3]", "base = [2.2, -0.45]", "section[1].cylinder", "coincide"),
        ("base = [0.9, -1.3]", "base = [4.4, -0.9]", "section[1].cylinder", "no lever arm"),
        ("stiffness = 9e7", "stiffness = 9e7, bore = 0.2", "section[1].cylinder.bore", "unknown"),
    ],
)
def test_bad_cylinder_specs_are_refused_naming_the_key(tmp_path, capsys, old, new, key, message):
    """make-urdf's cylinder and pivot height: the key, what is wrong, what would do."""
    assert old in _SPEC
    spec = tmp_path / "s.toml"
    spec.write_text(_SPEC.replace(old, new, 1))
    out = tmp_path / "o.urdf"
    code, _, err = _run(capsys, "make-urdf", str(spec), "-o", str(out))
    assert code == 2 and f"'{key}'" in err and message in err and not out.exists(), err
    assert err.count("\n") == 1
