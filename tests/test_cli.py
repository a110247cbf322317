"""The command line, called through main(argv) as a user would type it."""

from __future__ import annotations

import argparse
import json

import numpy as np
import pytest
from checks import run_cli as run
from conftest import BOOM_URDF

from boomkit.cli import main

BOOM = str(BOOM_URDF)


def test_info_lists_joints_links_and_mass(capsys):
    """`boomkit info` shows joint ranges in degrees, link beams and the total mass."""
    code, out, err = run(capsys, "info", BOOM)
    assert code == 0 and err == ""
    assert "j3" in out and "40.00°" in out and "-180.00°" in out
    assert "boom1" in out and "11.204" in out and "2.28e+08" in out
    assert "total mass 3925.21 kg" in out


def test_info_json_is_si(capsys):
    """`boomkit info --json` gives limits in rad and EI in N·m²."""
    code, out, _ = run(capsys, "info", BOOM, "--json")
    data = json.loads(out)
    j1 = next(j for j in data["joints"] if j["name"] == "j1")
    assert j1["upper"] == pytest.approx(np.pi / 2)
    boom1 = next(link for link in data["links"] if link["name"] == "boom1")
    assert boom1["beam"]["EI"] == 2.28e8 and boom1["length"] == pytest.approx(11.204)


@pytest.mark.parametrize("theory", ["linear", "second-order"])
def test_pose_json_states_its_theory(capsys, theory):
    """`pose --json --theory` says which statics it used, their iterations and warnings."""
    argv = ["pose", BOOM, "--q", "0", "53", "-5", "35", "--density", "19646", "--json"]
    code, out, err = run(capsys, *argv, "--theory", theory)
    data = json.loads(out)
    assert code == 0 and data["theory"] == theory and data["compensation"]["theory"] == theory
    if theory == "linear":
        # 1.2 % of the boom's length: linear statics are off by about 1.9 % here (README).
        assert data["iterations"] == 0 and len(data["warnings"]) == 1
        assert err.startswith("boomkit: warning: the deviation is 1.2 % of the boom's length")
    else:
        assert data["iterations"] >= 3 and data["warnings"] == [] and err == ""
        assert data["deviation"] == pytest.approx(0.30246, abs=5e-5)  # corotational FE


def test_large_deflection_is_computed_when_asked(capsys):
    """--allow-large-deflection computes what would be refused, with its warning."""
    argv = ["pose", BOOM, "--q", "0", "5", "-5", "35", "--density", "1e6", "--json"]
    code, out, err = run(capsys, *argv, "--allow-large-deflection", "--method", "none")
    assert code == 0 and json.loads(out)["deviation"] > 20 and "warning" in err


def test_second_order_study_has_its_iterations_and_counts_refusals(tmp_path, capsys):
    """A second-order study adds an iteration column; implausible poses are left out."""
    out = tmp_path / "s.csv"
    argv = ["study", BOOM, "--grid", "j1=5,j2=-5,j3=35", "--density", "7000", "1e6"]
    code, _, err = run(capsys, *argv, "--theory", "second-order", "-o", str(out))
    lines = out.read_text().splitlines()
    assert code == 0 and lines[0].endswith("second_order_iterations")
    # Iterated beyond the first map (far from buckling it stops at the second: issue 20).
    assert len(lines) == 2 and int(lines[1].split(",")[-1]) >= 2
    assert "1 pose(s) left out, deflecting beyond a quarter of the boom's length" in err


def test_pose_json_has_the_documented_keys(capsys):
    """`boomkit pose --json` prints q, endpoint.rigid/deflected, deviation, torques, links."""
    code, out, err = run(capsys, "pose", BOOM, "--q", "0", "5", "-5", "35", "--json")
    assert code == 0 and err == ""
    data = json.loads(out)
    np.testing.assert_allclose(data["q"], np.radians([0, 5, -5, 35]))
    np.testing.assert_allclose(data["endpoint"]["rigid"], [23.042, 0, 3.834], atol=5e-4)
    dev = np.subtract(data["endpoint"]["deflected"], data["endpoint"]["rigid"])
    assert data["deviation"] == pytest.approx(np.linalg.norm(dev))
    assert len(data["gravity_torque"]) == 4
    assert [link["name"] for link in data["links"]] == ["boom1", "boom2", "boom3"]
    for link in data["links"]:
        assert len(link["tip_deflection"]) == 3 and link["tip_rotation"] < 0


def test_pose_rad_equals_degrees(capsys):
    """--rad takes the same pose in radians."""
    _, deg, _ = run(capsys, "pose", BOOM, "--q", "10", "20", "-30", "15", "--json")
    rad = np.radians([10, 20, -30, 15]).astype(str)
    _, out, _ = run(capsys, "pose", BOOM, "--rad", "--json", "--q", *rad)
    assert json.loads(out)["deviation"] == pytest.approx(json.loads(deg)["deviation"], rel=1e-12)


def test_pose_table_is_in_mm_and_degrees(capsys):
    """The human table gives the endpoint in mm and the deviation near 179 mm."""
    code, out, _ = run(capsys, "pose", BOOM, "--q", "0", "5", "-5", "35")
    assert code == 0
    assert "23042.4" in out and "3834.1" in out
    assert "deviation                    179.1 mm" in out


def test_pose_table_gives_commanded_angles_and_the_change_in_millidegrees(capsys):
    """Each joint's commanded angle in degrees and its change in mdeg; the JSON keeps rad."""
    argv = ["pose", BOOM, "--q", "0", "5", "-5", "35"]
    _, out, _ = run(capsys, *argv)
    _, data, _ = run(capsys, *argv, "--json")
    dq = json.loads(data)["compensation"]["dq"]
    q_command = json.loads(data)["compensation"]["q_command"]
    j1 = next(line for line in out.splitlines() if line.startswith("j1 "))
    assert f"{np.degrees(q_command[1]):.4f}°" in j1
    assert f"{1000 * np.degrees(dq[1]):.2f} mdeg" in j1


def test_pose_loads_change_the_deviation(capsys):
    """--density, --payload and --line-mass each add deflection."""
    base = ["pose", BOOM, "--q", "0", "5", "-5", "35", "--json"]
    _, out, _ = run(capsys, *base)
    dev = json.loads(out)["deviation"]
    for extra in (["--density", "9000"], ["--payload", "200"], ["--line-mass", "29.5"]):
        _, out, _ = run(capsys, *base, *extra)
        assert json.loads(out)["deviation"] > dev * 1.05


def test_pose_beams_side_file_on_ur5(capsys, ur5_urdf, ur5_beams):
    """A third-party URDF deflects through --beams."""
    code, out, _ = run(
        capsys,
        "pose",
        str(ur5_urdf),
        "--beams",
        str(ur5_beams),
        "--json",
        "--q",
        "0",
        "-60",
        "60",
        "0",
        "0",
        "0",
    )
    assert code == 0 and json.loads(out)["deviation"] > 0


def test_pose_allows_outside_limits_when_asked(capsys):
    """--allow-outside-limits evaluates a pose beyond a joint range."""
    code, out, _ = run(
        capsys, "pose", BOOM, "--q", "0", "95", "-5", "35", "--allow-outside-limits", "--json"
    )
    assert code == 0 and json.loads(out)["deviation"] > 0


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (["pose", "missing.urdf", "--q", "0"], "missing.urdf: no such file"),
        (["pose", BOOM, "--q", "0", "5", "-5"], "--q needs 4 values (slew, j1, j2, j3), got 3"),
        (["pose", BOOM, "--q", "0", "5", "-5", "nan"], "joint value of j3 is not a finite number"),
        (["pose", BOOM, "--q", "0", "5", "inf", "1"], "joint value of j2 is not a finite number"),
        (
            ["pose", BOOM, "--q", "0", "95", "-5", "35"],
            "joint 'j1' = 1.65806 rad (95 deg) is outside",
        ),
        (["pose", BOOM, "--q", "0", "5", "-5", "x"], "argument --q: invalid number: 'x'"),
        (["pose", BOOM, "--q", "0", "5", "-5", "35", "--frame", "nose"], "no frame named 'nose'"),
        (
            ["pose", BOOM, "--q", "0", "5", "-5", "35", "--payload", "-3"],
            "payload must be a mass ≥ 0",
        ),
        (
            ["pose", BOOM, "--q", "0", "5", "-5", "35", "--density", "0"],
            "density must be a positive",
        ),
        (["info", "missing.urdf"], "missing.urdf: no such file"),
        (["pose", BOOM], "the following arguments are required: --q"),
        (
            ["pose", BOOM, "--q", "0", "5", "-5", "35", "--theory", "cubic"],
            "argument --theory: invalid choice: 'cubic'",
        ),
        (
            ["pose", BOOM, "--q", "0", "5", "-5", "35", "--density", "1e6"],
            "99.8 % of the boom's 23.99 m",
        ),
        (
            ["sensors", BOOM, "--q", "0", "5", "-5", "35", "--density", "1e6"],
            "likelier a unit slip",
        ),
    ],
)
def test_bad_input_gives_one_line_and_status_2(capsys, argv, message):
    """Each bad input: exit status 2, one line on stderr naming the problem, nothing on stdout."""
    code, out, err = run(capsys, *argv)
    assert code == 2
    assert out == ""
    assert err.count("\n") == 1 and message in err, err


@pytest.mark.parametrize(
    ("replacement", "message"),
    [
        ('EI="-2.74e7"', "beam of link 'boom2': EI=-2.74e7 must be a positive number in N·m²"),
        ('EI="soft"', "beam of link 'boom2': EI='soft' is not a number"),
    ],
)
def test_bad_beam_gives_one_line_and_status_2(capsys, tmp_path, replacement, message):
    """An invalid EI in the URDF is named with its link."""
    text = BOOM_URDF.read_text().replace('EI="2.74e+07"', replacement, 1)
    path = tmp_path / "bad.urdf"
    path.write_text(text)
    code, out, err = run(capsys, "pose", str(path), "--q", "0", "5", "-5", "35")
    assert code == 2 and out == "" and err.count("\n") == 1 and message in err, err


def test_malformed_xml_gives_one_line_and_status_2(capsys, tmp_path):
    """A truncated URDF is reported as malformed XML."""
    path = tmp_path / "cut.urdf"
    path.write_text(BOOM_URDF.read_text()[:1500])
    code, out, err = run(capsys, "info", str(path))
    assert code == 2 and out == "" and err.count("\n") == 1 and "malformed XML" in err


def test_side_file_with_unknown_link_gives_one_line_and_status_2(capsys, tmp_path):
    """A --beams file naming a link that does not exist lists the links."""
    side = tmp_path / "b.toml"
    side.write_text("[jib]\nEI = 1e6\n")
    code, out, err = run(capsys, "pose", BOOM, "--beams", str(side), "--q", "0", "5", "-5", "35")
    assert code == 2 and out == "" and err.count("\n") == 1
    assert "no link named 'jib'" in err and "boom1" in err


def test_pose_json_has_compensation_keys(capsys):
    """--method exact (the default) adds endpoint.compensated and the compensation object."""
    code, out, _ = run(capsys, "pose", BOOM, "--q", "0", "5", "-5", "35", "--json")
    data = json.loads(out)
    comp = data["compensation"]
    assert comp["method"] == "exact" and comp["limited"] == [] and comp["iterations"] >= 1
    assert comp["residual"] < 1e-6 and len(comp["dq"]) == 4
    np.testing.assert_allclose(
        data["endpoint"]["compensated"], data["endpoint"]["rigid"], atol=1e-6
    )


def test_pose_paper_method_and_sensors(capsys):
    """--method paper leaves tens of mm; --from-sensors gives the same without noise."""
    base = ["pose", BOOM, "--q", "0", "5", "-5", "35", "--json", "--method", "paper"]
    _, out, _ = run(capsys, *base)
    model = json.loads(out)["compensation"]
    _, out, _ = run(capsys, *base, "--from-sensors", "--at", "0.25", "0.5", "0.75", "1")
    sensed = json.loads(out)["compensation"]
    assert 0.01 < model["residual"] < 0.05
    assert sensed["source"] == "sensors"
    assert sensed["residual"] == pytest.approx(model["residual"], abs=1e-4)


def test_pose_table_reports_clamped_joint(capsys):
    """The table names a joint clamped at its limit."""
    code, out, _ = run(capsys, "pose", BOOM, "--q", "0", "5", "-5", "40")
    assert code == 0 and "clamped to their range: j3" in out


def test_sensors_json_and_seeded_monte_carlo(capsys):
    """`boomkit sensors` gives every method per link, and a reproducible Monte Carlo."""
    argv = ["sensors", BOOM, "--q", "0", "5", "-5", "35", "--json", "--noise-deg", "0.01"]
    _, out, _ = run(capsys, *argv, "--trials", "5", "--seed", "7")
    first = json.loads(out)
    _, out, _ = run(capsys, *argv, "--trials", "5", "--seed", "7")
    assert json.loads(out)["monte_carlo"] == first["monte_carlo"]
    link = first["links"][0]
    assert {"model", "laser", "eq24", "eq24_paper", "tip_angle", "fit"} <= set(link)
    assert link["fit"] == pytest.approx(link["model"], rel=1e-3)


def test_sensors_table(capsys):
    """The human table lists the methods in degrees with error rates."""
    code, out, _ = run(capsys, "sensors", BOOM, "--q", "0", "5", "-5", "35")
    assert code == 0 and "③ slope fit" in out and "② Δθ ≈ γ" in out and "%" in out


def _csv(tmp_path, text: str):
    path = tmp_path / "m.csv"
    path.write_text(text)
    return str(path)


def test_calibrate_writes_urdf_and_reports(capsys, tmp_path, boom):
    """`boomkit calibrate` fits EIs from a CSV, writes OUT.urdf and reports residuals."""
    lines = ["slew,j1,j2,j3,dx,dy,dz"]
    for pose in [(0, 5, -5, 35), (0, 37, -5, 35), (0, 53, -73, -49), (0, 20, -120, 10)]:
        d = boom.pose(np.radians(pose)).deviation_vector
        lines.append(",".join(str(v) for v in (*pose, *d)))
    measurements = _csv(tmp_path, "\n".join(lines) + "\n")
    out = tmp_path / "cal.urdf"
    code, text, err = run(capsys, "calibrate", BOOM, measurements, "-o", str(out), "--json")
    assert code == 0 and err == ""
    data = json.loads(text)
    assert [link["name"] for link in data["links"]] == ["boom1", "boom2", "boom3"]
    np.testing.assert_allclose(
        [link["EI"] for link in data["links"]], [2.28e8, 2.74e7, 1e7], rtol=5e-3
    )
    assert len(data["residuals"]) == 4 and data["rms"] < 1e-6 and out.is_file()
    code, text, _ = run(capsys, "calibrate", BOOM, measurements, "-o", str(out))
    assert code == 0 and "RMS residual" in text


@pytest.mark.parametrize(
    ("csv_text", "message"),
    [
        ("slew,j1,j2,j3,dx,dy\n0,5,-5,35,0,0\n", "missing column(s) dz"),
        ("slew,j1,j2,j3,dx,dy,dz\n0,5,-5,35,0,0,0\n0,5,x,35,0,0,0\n", "row 3, column 'j2': 'x'"),
        ("q0,q1,q2,dx,dy,dz\n0,5,-5,0,0,0\n", "3 joint column(s), but the boom has 4 joints"),
        ("slew,j1,j2,j3,dx,dy,dz\n0,5,-5,35,0,0\n", "row 2 has 6 cells, the header has 7"),
        ("slew,j1,jib,j3,dx,dy,dz\n0,5,-5,35,0,0,0\n", "unknown column(s) jib"),
        ("slew,j1,j2,j3,dx,dy,dz\n0,95,-5,35,0,0,0\n", "row 2: joint 'j1'"),
    ],
)
def test_calibrate_raises_if_csv_is_malformed(capsys, tmp_path, csv_text, message):
    """A malformed measurement CSV names the row and column; exit status 2."""
    out = tmp_path / "cal.urdf"
    code, text, err = run(capsys, "calibrate", BOOM, _csv(tmp_path, csv_text), "-o", str(out))
    assert code == 2 and text == "" and err.count("\n") == 1 and message in err, err
    assert not out.exists()


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (["--at", "0", "0.5", "1"], "a sensor at x = 0 coincides with the reference"),
        (["--at", "0.5", "0.5", "1"], "two sensors share one position"),
        (["--noise-deg", "-1"], "argument --noise-deg: '-1' is no standard deviation"),
        (["--trials", "0", "--noise-deg", "0.01"], "--trials must be ≥ 1"),
    ],
)
def test_sensors_bad_layout_gives_one_line_and_status_2(capsys, argv, message):
    """Bad sensor layouts and options are refused with one line."""
    code, out, err = run(capsys, "sensors", BOOM, "--q", "0", "5", "-5", "35", *argv)
    assert code == 2 and out == "" and err.count("\n") == 1 and message in err, err


@pytest.mark.parametrize(
    "command", ["info", "pose", "sensors", "view", "study", "make-urdf", "calibrate"]
)
def test_help_ends_with_examples_that_parse_and_shows_defaults(capsys, command):
    """Each --help ends with worked examples (which parse as written) and shows defaults."""
    import shlex

    from boomkit.cli import EXAMPLES, get_argument_parser

    with pytest.raises(SystemExit):
        main([command, "--help"])
    text = capsys.readouterr().out
    assert "examples:" in text and text.rstrip().endswith(EXAMPLES[command].splitlines()[-1])
    if command not in ("info", "make-urdf"):
        assert "(default: " in text
    parser = get_argument_parser()
    for line in EXAMPLES[command].splitlines()[1:]:
        first = shlex.split(line.split("&&")[0])
        parser.parse_args(first[1:])


def test_every_subcommand_has_examples_that_parse():
    """Every subcommand's --help closes with examples of itself, and each parses as written."""
    import shlex

    from boomkit.cli import get_argument_parser

    parser = get_argument_parser()
    (sub,) = [a for a in parser._actions if isinstance(a, argparse._SubParsersAction)]
    assert len(sub.choices) >= 10
    for name, subparser in sub.choices.items():
        lines = (subparser.epilog or "").splitlines()
        assert lines[:1] == ["examples:"] and len(lines) > 1, f"'{name}' has no examples"
        for line in lines[1:]:
            # `… -o OUT && boomkit info OUT`: each boomkit command of the line parses.
            commands: list[list[str]] = [[]]
            for word in shlex.split(line):
                if word == "&&":
                    commands.append([])
                else:
                    commands[-1].append(word)
            assert commands[0][:2] == ["boomkit", name], f"{name}: {line!r} is not of it"
            for argv in commands:
                if argv[0] == "boomkit":
                    assert callable(parser.parse_args(argv[1:]).func), line


def test_the_load_options_are_read_in_cli_loads_alone():
    """No command module defines or reads a load flag: boomkit/cli/loads.py owns them all."""
    import re
    from pathlib import Path

    import boomkit.cli

    flags = "density|payload|line.mass|wind.pressure|wind.direction|tip.force"
    use = re.compile(rf"args\.({flags})\b|[\"']--({flags})[\"']")
    for module in Path(boomkit.cli.__file__).parent.glob("*.py"):
        if module.name != "loads.py":
            assert not use.search(module.read_text()), f"{module.name} touches a load flag"


# --- Progress on a terminal, silence in a pipe ------------------------------------------

CHROMIUM = "/usr/bin/chromium"


def _run_with_stderr(argv: list[str], cwd, terminal: bool) -> tuple[int, str, str]:
    """Run ``boomkit argv``, stderr on a pseudo-terminal (``terminal``) or a pipe.

    Returns the status, stdout and everything written to stderr. The process runs in a
    session of its own, killed whole if the test fails on the way.
    """
    import fcntl
    import os
    import struct
    import subprocess
    import termios
    import threading

    from processes import BOOMKIT, PATIENCE, kill_group

    master = slave = -1
    if terminal:
        master, slave = os.openpty()
        # A terminal 100 columns wide (a fresh pty is 0 × 0).
        fcntl.ioctl(slave, termios.TIOCSWINSZ, struct.pack("HHHH", 24, 100, 0, 0))
    process = subprocess.Popen(
        [*BOOMKIT, *argv],
        cwd=cwd,
        stdin=subprocess.DEVNULL,
        stdout=subprocess.PIPE,
        stderr=slave if terminal else subprocess.PIPE,
        start_new_session=True,
    )
    chunks: list[bytes] = []

    def read_terminal() -> None:
        while True:
            try:
                data = os.read(master, 4096)
            except OSError:  # EIO: the process closed its end
                return
            if not data:
                return
            chunks.append(data)

    try:
        if terminal:
            os.close(slave)
            reader = threading.Thread(target=read_terminal, daemon=True)
            reader.start()
            out, _ = process.communicate(timeout=PATIENCE)
            reader.join(timeout=PATIENCE)
            err = b"".join(chunks).decode(errors="replace")
        else:
            out, err_bytes = process.communicate(timeout=PATIENCE)
            err = err_bytes.decode(errors="replace")
        return process.returncode, out.decode(), err
    finally:
        kill_group(process)
        if terminal:
            os.close(master)


def _long_commands(tmp_path) -> dict[str, list[str]]:
    """A small case of every command that shows progress."""
    from conftest import ROOT

    (tmp_path / "line.csv").write_text("x,y,z\n15,0,8\n16,0,8\n")
    spec = str(ROOT / "urdf" / "specs" / "boom_36m_4r.toml")
    return {
        "study": ["study", BOOM, "--random", "200", "-o", "s.csv"],
        "path": ["path", BOOM, "--waypoints", "line.csv", "-o", "t.csv"],
        "sweep": ["sweep", spec, "--vary", "section.1.box.height=0.9|1.0", "--random", "20"]
        + ["-o", "designs.csv"],
        "reach": ["reach", BOOM, "--target", "15", "0", "8"],
        "view --html": ["view", BOOM, "--q", "0", "5", "-5", "35", "--q", "0", "53", "-73"]
        + ["-49", "--html", "two.html"],
    }


#: What tqdm draws of a bar (a percentage and its bar, or a rate).
BAR = ("%|", "/s]")


@pytest.mark.parametrize("command", ["study", "path", "sweep", "reach", "view --html"])
def test_long_commands_show_a_bar_on_a_terminal_and_nothing_in_a_pipe(tmp_path, command):
    """On a terminal stderr holds tqdm's bar; piped, the same command writes none."""
    argv = _long_commands(tmp_path)[command]
    code, out, err = _run_with_stderr(argv, tmp_path, terminal=True)
    assert code == 0, err
    assert any(mark in err for mark in BAR) and "\r" in err, err
    assert err.lstrip("\r").startswith(command.split()[0] + ":"), err  # named by its command
    code, piped_out, piped = _run_with_stderr(argv, tmp_path, terminal=False)
    assert code == 0, piped
    assert not any(mark in piped for mark in BAR) and "\r" not in piped, piped
    assert piped_out == out.replace("\r\n", "\n")


def test_view_png_shows_its_steps_and_chromium_rendering_on_a_terminal(tmp_path):
    """`view --png` on a terminal: the poses, then 'rendering in Chromium', then cleared."""
    import os
    from pathlib import Path

    if not Path(CHROMIUM).exists():
        (pytest.fail if os.environ.get("CI") else pytest.skip)(f"{CHROMIUM} not found")
    argv = ["view", BOOM, "--q", "0", "5", "-5", "35", "--png", "pose.png"]
    code, out, err = _run_with_stderr(argv, tmp_path, terminal=True)
    assert code == 0 and out == "wrote pose.png\n", err
    assert "view: rendering in Chromium" in err and "%|" in err
    assert err.endswith("\r"), err  # the bar cleared: the terminal is left as it was


def test_the_progress_helper_is_a_silent_bar_when_disabled_and_ticks_while_blocked(capsys):
    """progress(…, enabled=False) draws nothing; ticking() redraws a live bar meanwhile."""
    import threading

    from boomkit.cli.common import progress, ticking

    with progress(10, "quiet", enabled=False) as bar, ticking(bar):
        bar.update(10)
    assert capsys.readouterr().err == ""
    redrawn = threading.Event()
    with progress(3, "busy", enabled=True) as bar:
        bar.refresh = redrawn.set  # type: ignore[method-assign]
        with ticking(bar, every=0.01):
            # Synchronised on the redraw itself: it comes while this block is held.
            assert redrawn.wait(timeout=30)
    assert "busy" in capsys.readouterr().err


# --- Help ---------------------------------------------------------------------------


def _subcommand_parsers():
    from boomkit.cli import get_argument_parser

    parser = get_argument_parser()
    sub = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
    return sub.choices


def _option_helps(parser: argparse.ArgumentParser) -> dict[str, str]:
    """Each option's help as --help prints it (defaults added), on one line."""
    formatter = parser._get_formatter()
    return {
        "/".join(a.option_strings) or a.dest: " ".join(formatter._expand_help(a).split())
        for a in parser._actions
        if a.help not in (None, argparse.SUPPRESS)
    }


@pytest.mark.parametrize("name", sorted(_subcommand_parsers()))
def test_every_default_is_printed_once_as_the_user_types_it(name):
    """No option's help says its default twice, as a Python list, or as None/False."""
    parser = _subcommand_parsers()[name]
    text = parser.format_help()
    assert "(default: None)" not in text and "(default: False)" not in text
    assert "[0.333" not in text and "0.3333" not in text and "(default: [" not in text
    for option, help_text in _option_helps(parser).items():
        assert help_text.lower().count("default") <= 1, (option, help_text)
        action = next(a for a in parser._actions if "/".join(a.option_strings) == option or
                      a.dest == option)  # fmt: skip
        if action.required:
            assert "(default:" not in help_text, (option, help_text)
    # Words are not cut at their hyphens: 'second-order' stays whole.
    if "--theory" in text:
        assert "second-order" in " ".join(text.split())
        assert "'second-\n" not in text


def test_help_defaults_read_in_the_users_terms():
    """Degrees and counts as typed: 5 not 5.0, 1/3 2/3 1, 20,000,000, exact not ['exact']."""
    parsers = _subcommand_parsers()
    path = _option_helps(parsers["path"])
    assert path["--max-joint-step"].endswith("[deg] (default: 5)")
    assert path["--step"].endswith("(default: 0.1)")
    study = _option_helps(parsers["study"])
    assert study["--method"].endswith("(default: exact)")
    assert study["--at"].endswith("(default: 1/3 2/3 1)")
    assert study["--max-poses"].endswith("(default: 20,000,000)")
    assert study["--seed"].endswith("(default: 0)")
    assert study["--theory"].endswith("(default: linear)")
    assert "(default" not in study["-o/--output"].replace("(default: stdout)", "")
    assert "(default" not in _option_helps(parsers["make-urdf"])["-o/--output"]


def test_reach_help_speaks_of_reach_and_path_help_of_path():
    """The --pitch of reach is about its target (no word of path); path's about its samples."""
    reach = _option_helps(_subcommand_parsers()["reach"])
    assert "path" not in reach["--pitch"] and "target" in reach["--pitch"]
    assert "path" not in reach["--from"] and "waypoint" not in reach["--rad"]
    path = _option_helps(_subcommand_parsers()["path"])
    assert "waypoints" in path["--pitch"] and "sample" in path["--from"]
    assert "--max-joint-step" in path["--rad"]


def test_pose_json_and_table_give_stress_and_utilisation(tmp_path, capsys):
    """`pose --json` links carry max_stress, max_stress_at and utilisation = σ / f_y."""
    from stressed_boom import F_Y, stressed_urdf

    import boomkit

    urdf = stressed_urdf(tmp_path)
    assert main(["pose", str(urdf), "--q", "0", "30", "-60", "-30", "--json"]) == 0
    links = json.loads(capsys.readouterr().out)["links"]
    boom = boomkit.load(urdf)
    state = boom.pose(np.radians([0, 30, -60, -30]))
    for got, link in zip(links, state.links, strict=True):
        assert got["max_stress"] == pytest.approx(link.max_stress, rel=1e-12)
        assert got["utilisation"] == pytest.approx(got["max_stress"] / F_Y, rel=1e-12)
        assert 0.0 <= got["max_stress_at"] <= got["length"]
    assert main(["pose", str(urdf), "--q", "0", "30", "-60", "-30"]) == 0
    table = capsys.readouterr().out
    assert "σ max [MPa]" in table and "utilisation" in table
    # Without f_y the stress is there, the utilisation null; without W neither.
    bare = stressed_urdf(tmp_path, f_y=None)
    assert main(["pose", str(bare), "--q", "0", "30", "-60", "-30", "--json"]) == 0
    links = json.loads(capsys.readouterr().out)["links"]
    assert all(x["max_stress"] > 0 and x["utilisation"] is None for x in links)
    assert main(["pose", str(BOOM_URDF), "--q", "0", "30", "-60", "-30", "--json"]) == 0
    links = json.loads(capsys.readouterr().out)["links"]
    assert all(x["max_stress"] is None and x["utilisation"] is None for x in links)
