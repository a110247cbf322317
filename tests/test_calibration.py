"""Stiffness calibration from measured endpoint deviations."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import boomkit
from boomkit.calibration import (
    Measurements,
    Readings,
    calibrate,
    read_readings,
    with_luffing_stiffness,
    write_calibrated_urdf,
)

TRUE_EI = np.array([2.28e8, 2.74e7, 1.0e7])
POSES = np.radians(
    [
        (0, 5, -5, 35),
        (0, 37, -5, 35),
        (0, 53, -73, -49),
        (0, 85, -73, -49),
        (30, 20, -120, 10),
        (0, 60, -30, -90),
        (-45, 10, -60, 30),
        (0, 45, -150, -100),
    ]
)


@pytest.fixture(scope="module")
def measured(boom) -> Measurements:
    """Deviations of the bundled boom (the truth) at eight poses."""
    return Measurements(POSES, np.array([boom.pose(q).deviation_vector for q in POSES]))


@pytest.fixture(scope="module")
def wrong(boom) -> boomkit.Boom:
    """The bundled boom with deliberately wrong luffing stiffnesses."""
    return with_luffing_stiffness(boom, np.array([1.5e8, 5.0e7, 2.0e7]))


def test_calibration_recovers_the_true_ei_within_half_a_percent(wrong, measured):
    """From a wrong start, noise-free measurements give back every EI within 0.5 %."""
    result = calibrate(wrong, measured)
    np.testing.assert_allclose(result.ei_fit, TRUE_EI, rtol=5e-3)
    assert result.rms < 1e-6 and result.warnings == ()


def test_calibration_with_noise_degrades_gracefully_and_says_how_much(wrong, measured):
    """With 2 mm noise the fit stays within three reported standard deviations."""
    rng = np.random.default_rng(11)
    noisy = Measurements(measured.q, measured.deviation + rng.normal(0, 0.002, (len(POSES), 3)))
    result = calibrate(wrong, noisy)
    error = np.abs(result.ei_fit / TRUE_EI - 1)
    assert np.all(result.ei_relative_std > 0)
    assert np.all(error < 3 * result.ei_relative_std + 1e-3)
    assert 1e-3 < result.rms < 5e-3


def test_calibration_warns_when_poses_are_too_few(wrong, measured):
    """One pose cannot determine three stiffnesses: a warning names the links."""
    result = calibrate(wrong, Measurements(measured.q[:1], measured.deviation[:1]))
    assert any("do not determine the stiffness of" in w for w in result.warnings)


def test_calibration_warns_when_poses_are_degenerate(wrong, measured):
    """The same pose measured five times determines no more than once."""
    q = np.repeat(measured.q[:1], 5, axis=0)
    d = np.repeat(measured.deviation[:1], 5, axis=0)
    result = calibrate(wrong, Measurements(q, d))
    assert any("do not determine" in w for w in result.warnings)


def test_a_link_with_no_compliance_becomes_rigid(boom, wrong):
    """Measurements of a boom whose last link is rigid fit that link as EI = inf."""
    truth = with_luffing_stiffness(boom, np.array([2.28e8, 2.74e7, np.inf]))
    meas = Measurements(POSES, np.array([truth.pose(q).deviation_vector for q in POSES]))
    result = calibrate(wrong, meas)
    assert np.isinf(result.ei_fit[2])
    assert any("'boom3' fits best as rigid" in w for w in result.warnings)
    np.testing.assert_allclose(result.ei_fit[:2], TRUE_EI[:2], rtol=5e-3)


def test_written_urdf_changes_only_the_ei_values(boom, measured, tmp_path):
    """Calibrating a wrong URDF file writes it back with only the <beam> EI values changed."""
    text = boom.urdf_path.read_text()
    for true, bad in (("2.28e+08", "1.5e8"), ("2.74e+07", "5e7"), ('EI="1e+07"', 'EI="2e7"')):
        text = text.replace(true, bad, 1)
    start = tmp_path / "wrong.urdf"
    start.write_text(text)
    wrong = boomkit.load(start)
    result = calibrate(wrong, measured)
    out = write_calibrated_urdf(wrong, result, tmp_path / "cal.urdf")
    original = start.read_text().splitlines()
    written = out.read_text().splitlines()
    changed = [(a, b) for a, b in zip(original, written, strict=True) if a != b]
    assert len(written) == len(original) and len(changed) == 3
    for a, b in changed:
        # Identical once the EI value is taken out.
        assert a.split(' EI="')[0] == b.split(' EI="')[0]
        assert a.split(' EI="')[1].split('"', 1)[1] == b.split(' EI="')[1].split('"', 1)[1]
    fitted = [f.spec.EI for f in boomkit.load(out).flex_links]
    np.testing.assert_allclose(fitted, TRUE_EI, rtol=5e-3)


def test_a_commented_out_link_is_left_alone(boom, measured, tmp_path):
    """A comment holding a copy of a link keeps its text; the real <beam> gets the fit."""
    text = boom.urdf_path.read_text()
    copy = '<!-- <link name="boom1"><beam EI="9.99e+99"/></link> -->\n'
    start = tmp_path / "commented.urdf"
    start.write_text(
        text.replace("<robot", copy + "<robot", 1).replace('EI="2.28e+08"', 'EI="1.5e8"', 1)
    )
    wrong = boomkit.load(start)
    out = write_calibrated_urdf(wrong, calibrate(wrong, measured), tmp_path / "cal.urdf")
    written = out.read_text()
    assert copy in written
    np.testing.assert_allclose(boomkit.load(out).flex_links[0].spec.EI, TRUE_EI[0], rtol=5e-3)


def test_an_undetermined_fit_is_refused_unless_asked(boom, tmp_path, capsys):
    """Three identical poses leave links undetermined: exit 2, nothing written; never ±0 %."""
    from boomkit.cli import main

    csv = tmp_path / "same.csv"
    state = boom.pose(np.radians([0, 5, -5, 35]))
    dx, dy, dz = (float(v) for v in state.deviation_vector)
    csv.write_text("slew,j1,j2,j3,dx,dy,dz\n" + f"0,5,-5,35,{dx!r},{dy!r},{dz!r}\n" * 3)
    out = tmp_path / "o.urdf"
    assert main(["calibrate", str(boom.urdf_path), str(csv), "-o", str(out)]) == 2
    err = capsys.readouterr().err
    assert "do not determine the stiffness of" in err and "nothing was written" in err
    assert not out.exists()
    assert (
        main(
            [
                "calibrate",
                str(boom.urdf_path),
                str(csv),
                "-o",
                str(out),
                "--allow-undetermined",
                "--json",
            ]
        )
        == 0
    )
    data = json.loads(capsys.readouterr().out)
    assert all(link["EI_relative_std"] != 0 for link in data["links"])


def test_measurements_in_millimetres_are_named(boom, tmp_path, capsys):
    """A CSV of deviations in mm (179 for 0.179 m) is refused as a likely unit slip."""
    from boomkit.cli import main

    csv = tmp_path / "mm.csv"
    csv.write_text("slew,j1,j2,j3,dx,dy,dz\n0,5,-5,35,40,0,-175\n0,53,-73,-49,-43,0,-93\n")
    assert main(["calibrate", str(boom.urdf_path), str(csv), "-o", str(tmp_path / "o.urdf")]) == 2
    assert "millimetres where metres are meant?" in capsys.readouterr().err


FRACTIONS = (1.0 / 3.0, 2.0 / 3.0, 1.0)
OTHER_POSES = np.radians([(0, 20, -40, 0), (10, 70, -100, -60), (0, 30, -170, 20)])


def _readings(boom, q, seed, noise_deg=0.01):
    """Readings − reference of the bundled boom (the truth) with Gaussian sensor noise."""
    from boomkit.sensors import Inclinometers, inclinations

    engine = boom.engine()
    state = engine.evaluate(q, sensor_fractions=FRACTIONS)
    errors = Inclinometers(FRACTIONS, noise_deg=noise_deg).draw(
        np.random.default_rng(seed), len(boom.flex_links), trials=len(q)
    )
    reference, angles, _ = inclinations(engine, state, errors)
    return Readings(q, FRACTIONS, angles - reference[..., None])


def test_inclinometers_alone_recover_ei_within_the_reported_uncertainty(boom, wrong):
    """Eight poses, 0.01° noise: every EI within 3σ, and the calibrated model predicts."""
    result = calibrate(wrong, None, readings=_readings(boom, POSES, seed=5))
    error = np.abs(result.ei_fit / TRUE_EI - 1)
    assert np.all(error < 3 * result.ei_relative_std)
    assert np.all(result.ei_relative_std < 0.2) and result.warnings == ()
    truth = boom.study(OTHER_POSES, methods=())[0].deviation_vector
    before = wrong.study(OTHER_POSES, methods=())[0].deviation_vector
    after = with_luffing_stiffness(boom, result.ei_fit).study(OTHER_POSES, methods=())[0]
    miss_before = np.linalg.norm(before - truth, axis=1)
    miss_after = np.linalg.norm(after.deviation_vector - truth, axis=1)
    assert np.all(miss_after < 0.25 * miss_before)
    assert math.degrees(result.reading_rms) == pytest.approx(0.01 * math.sqrt(2), rel=0.35)


def test_inclinometer_uncertainty_is_honest_over_many_noise_draws(boom, wrong):
    """Over 40 noise draws about 68 % of the fitted EIs fall within their reported 1σ."""
    inside = []
    for seed in range(40):
        result = calibrate(wrong, None, readings=_readings(boom, POSES, seed=100 + seed))
        inside.append(np.abs(result.ei_fit / TRUE_EI - 1) < result.ei_relative_std)
    share = float(np.mean(inside))
    assert 0.55 < share < 0.82, share


def test_combined_fit_of_endpoints_and_readings(boom, wrong, measured):
    """Three endpoint poses and five poses of readings fit together, both residuals small."""
    rng = np.random.default_rng(2)
    endpoints = Measurements(POSES[:3], measured.deviation[:3] + rng.normal(0, 1e-3, (3, 3)))
    readings = _readings(boom, POSES[3:], seed=9)
    result = calibrate(wrong, endpoints, readings=readings)
    error = np.abs(result.ei_fit / TRUE_EI - 1)
    assert np.all(error < 3 * result.ei_relative_std)
    assert result.residuals.shape == (3, 3) and result.reading_residuals.shape == (5, 3, 3)
    assert result.rms < 4e-3 and math.degrees(result.reading_rms) < 0.03


def test_one_pose_of_readings_determines_every_link(boom, wrong):
    """A reading depends on its own link only: one pose conditions the system perfectly."""
    result = calibrate(wrong, None, readings=_readings(boom, POSES[:1], seed=1, noise_deg=0.0))
    assert result.condition == pytest.approx(1.0, abs=1e-6)
    np.testing.assert_allclose(result.ei_fit, TRUE_EI, rtol=1e-6)


def test_cli_calibrates_from_a_study_of_simulated_readings(boom, tmp_path, capsys):
    """``study --sensors`` writes readings that ``calibrate --inclinometers`` reads back."""
    from boomkit.cli import main

    readings = tmp_path / "readings.csv"
    grid = "j1=10:80:35,j2=-150:-30:60,j3=-49|35"
    args = ["study", str(boom.urdf_path), "--grid", grid, "--sensors", "--noise-deg", "0.01"]
    assert main([*args, "--method", "none", "-o", str(readings)]) == 0
    out = tmp_path / "cal.urdf"
    code = main(
        ["calibrate", str(boom.urdf_path), str(readings), "--inclinometers", "-o", str(out)]
    )
    assert code == 0
    text = capsys.readouterr().out
    assert "18 poses of inclinometer readings" in text
    fitted = boomkit.load(out)
    ei = np.array([f.spec.EI for f in fitted.flex_links])
    assert np.all(np.abs(ei / TRUE_EI - 1) < 0.15)


@pytest.mark.parametrize(
    ("header", "message"),
    [
        ("q0_deg,q1_deg,q2_deg,q3_deg,boom1_gamma1_deg", "missing boom1_gamma2_deg"),
        ("q0_deg,q1_deg,q2_deg,q3_deg,boom9_gamma1_deg", "name no sensor of this layout"),
        ("a,b,boom1_gamma1_deg", "missing"),
    ],
)
def test_cli_refuses_bad_reading_files(boom, tmp_path, capsys, header, message):
    """A reading CSV without the layout's columns: one line, status 2, nothing written."""
    from boomkit.cli import main

    path = tmp_path / "r.csv"
    path.write_text(header + "\n" + ",".join(["1"] * len(header.split(","))) + "\n")
    out = tmp_path / "o.urdf"
    code = main(["calibrate", str(boom.urdf_path), str(path), "--inclinometers", "-o", str(out)])
    err = capsys.readouterr().err
    assert code == 2 and message in err and not out.exists()


def test_cli_refuses_readings_of_another_load_case(boom, tmp_path, capsys):
    """A study's readings under density 7000 are not fitted as URDF masses, nor two cases as one."""
    from boomkit.cli import main

    grid = "j1=10:80:70,j2=-150:-30:120,j3=-49|35"
    base = ["study", str(boom.urdf_path), "--grid", grid, "--sensors", "--method", "none"]
    one, two = tmp_path / "one.csv", tmp_path / "two.csv"
    assert main([*base, "--density", "7000", "-o", str(one)]) == 0
    assert main([*base, "--density", "7000", "9000", "-o", str(two)]) == 0
    capsys.readouterr()
    out = tmp_path / "o.urdf"
    cal = ["calibrate", str(boom.urdf_path), "--inclinometers", "-o", str(out)]
    assert main([*cal, str(one)]) == 2
    assert "give --density 7000" in capsys.readouterr().err
    assert main([*cal, str(two)]) == 2
    assert "several load cases" in capsys.readouterr().err
    assert not out.exists()
    assert main([*cal, str(one), "--density", "7000"]) == 0


# -- readings no plausible boom reads, and fits their σ cannot explain (issue 21) ---------
def _write_readings(path, readings, scale=1.0, column=None):
    """A readings CSV (q0_deg … and LINK_gammaJ_deg), one column or every one × ``scale``."""
    links = ["boom1", "boom2", "boom3"]
    cols = [f"{link}_gamma{j}_deg" for link in links for j in (1, 2, 3)]
    gamma = np.degrees(readings.gamma).reshape(len(readings.q), -1)
    lines = [",".join([f"q{k}_deg" for k in range(4)] + cols)]
    for q, row in zip(np.degrees(readings.q), gamma, strict=True):
        cells = [
            v * (scale if column in (None, c) else 1.0) for c, v in zip(cols, row, strict=True)
        ]
        lines.append(",".join(repr(float(v)) for v in [*q, *cells]))
    path.write_text("\n".join(lines) + "\n")
    return path


@pytest.mark.parametrize(
    ("scale", "column", "words"),
    [
        (1000.0, None, ("boom1_gamma1_deg", "millidegrees where degrees are meant?")),
        (math.pi / 180, None, ("boom1_gamma1_deg", "radians where degrees are meant?", "1/5")),
        (math.pi / 180, "boom2_gamma3_deg", ("boom2_gamma3_deg", "radians where degrees")),
        (-1.0, None, ("boom1_gamma1_deg", "opposite sign")),
    ],
)
def test_readings_in_another_unit_are_refused_naming_the_column(
    boom, tmp_path, capsys, scale, column, words
):
    """Readings in another unit or sign are refused: one line naming the column.

    Millidegrees (EIs 1000× too soft), radians (57× too stiff), one column in radians (one
    link moved alone), the paper's sign; nothing written.
    """
    from boomkit.cli import main

    path = _write_readings(tmp_path / "r.csv", _readings(boom, POSES, seed=5), scale, column)
    out = tmp_path / "o.urdf"
    code = main(["calibrate", str(boom.urdf_path), str(path), "--inclinometers", "-o", str(out)])
    captured = capsys.readouterr()
    assert code == 2 and not out.exists() and captured.out == ""
    assert len(captured.err.strip().splitlines()) == 1
    assert all(w in captured.err for w in words), captured.err


def test_a_reading_beyond_any_bending_is_refused_whatever_the_model(boom, wrong):
    """A reading of 20° where the model reads almost nothing: beyond 0.3 rad of bending."""
    from boomkit.errors import ReadingUnitError

    readings = _readings(boom, POSES[:2], seed=1, noise_deg=0.0)
    gamma = readings.gamma.copy()
    gamma[1, 2, 0] = math.radians(20.0)  # boom3's first sensor reads next to nothing
    with pytest.raises(ReadingUnitError) as err:
        calibrate(wrong, None, readings=Readings(readings.q, FRACTIONS, gamma))
    assert err.value.column == "boom3_gamma1_deg" and "at most 17.2° = 0.3 rad" in str(err.value)


def test_readings_of_another_boom_warn_on_stderr_with_both_figures(boom, tmp_path, capsys):
    """Readings of another boom are fitted and written, with one loud line on stderr.

    The 36 m boom's readings under the 24 m boom's link names; the line gives the
    residual, the σ and what to check.
    """
    from boomkit.cli import main

    other = tmp_path / "r36.csv"
    grid = "j1=10:80:35,j2=-150:-30:60,j3=-49|-5,j4=0"
    urdf36 = boom.urdf_path.parent / "boom_36m_4r.urdf"
    args = ["study", str(urdf36), "--grid", grid, "--sensors", "--noise-deg", "0.01"]
    assert main([*args, "--method", "none", "-o", str(other)]) == 0
    lines = other.read_text().splitlines()
    header = lines[0].split(",")
    keep = [k for k, h in enumerate(header) if not h.startswith("boom4") and h != "q4_deg"]
    renamed = tmp_path / "r.csv"
    renamed.write_text(
        "\n".join(",".join(line.split(",")[k] for k in keep) for line in lines) + "\n"
    )
    capsys.readouterr()
    out = tmp_path / "o.urdf"
    cal = ["calibrate", str(boom.urdf_path), str(renamed), "--inclinometers", "-o", str(out)]
    assert main(cal) == 0 and out.exists()
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("boomkit: warning: the reading residuals (RMS")
    assert "stated σ of 0.01° per reading" in err[0] and "--angle-sigma" in err[0]


def test_a_fit_within_its_sigma_says_nothing_on_stderr(boom, wrong, measured):
    """Readings with 0.01° noise at σ 0.01°, endpoints within 1 mm: no misfit warning."""
    readings = _readings(boom, POSES, seed=5)
    rng = np.random.default_rng(4)
    endpoints = Measurements(measured.q, measured.deviation + rng.normal(0, 1e-3, (8, 3)))
    result = calibrate(wrong, endpoints, readings=readings)
    assert result.misfits == () and result.warnings == ()


def test_endpoint_residuals_beyond_their_sigma_are_warned_about(wrong, measured):
    """Deviations with 6 mm noise fitted at the stated 1 mm: a misfit warning with figures."""
    rng = np.random.default_rng(3)
    noisy = Measurements(measured.q, measured.deviation + rng.normal(0, 6e-3, (8, 3)))
    result = calibrate(wrong, noisy)
    (misfit,) = result.misfits
    assert misfit in result.warnings
    assert misfit.startswith("the endpoint residuals (RMS ") and "1 mm per coordinate" in misfit
    assert calibrate(wrong, noisy, position_sigma=6e-3).misfits == ()


@pytest.mark.parametrize(
    ("argv", "words"),
    [
        (["--angle-sigma", "-1"], ("argument --angle-sigma: '-1'", "> 0 in degrees")),
        (["--angle-sigma", "inf"], ("--angle-sigma: 'inf'",)),
        (["--position-sigma", "0"], ("argument --position-sigma: '0'", "in millimetres")),
    ],
)
def test_a_bad_sigma_is_named_by_its_option_in_its_unit(boom, tmp_path, capsys, argv, words):
    """`--angle-sigma -1`: the option and the value as given, not angle_sigma in radians."""
    from boomkit.cli import main

    path = _write_readings(tmp_path / "r.csv", _readings(boom, POSES[:2], seed=5))
    out = tmp_path / "o.urdf"
    cal = ["calibrate", str(boom.urdf_path), str(path), "--inclinometers", "-o", str(out)]
    with pytest.raises(SystemExit) as exit_:  # argparse's usage error
        main([*cal, *argv])
    err = capsys.readouterr().err
    assert exit_.value.code == 2 and len(err.strip().splitlines()) == 1
    assert all(w in err for w in words) and "angle_sigma" not in err and not out.exists()


_HEADER = "q0_deg,q1_deg,q2_deg,q3_deg," + ",".join(
    f"boom{i}_gamma{j}_deg" for i in (1, 2, 3) for j in (1, 2, 3)
)


def _read_or_refuse(boom, text):
    """Read a readings CSV of ``text`` and fit it: a Calibration, or a BoomkitError."""
    import tempfile

    from boomkit.errors import BoomkitError

    with tempfile.TemporaryDirectory() as folder:
        path = Path(folder) / "r.csv"
        path.write_bytes(text.encode("utf-8", "surrogatepass"))
        try:
            readings = read_readings(path, boom, FRACTIONS)
            return calibrate(boom, None, readings=readings, passes=1)
        except BoomkitError as exc:
            assert str(exc) and "Traceback" not in str(exc)
            return exc


@settings(max_examples=60, deadline=None)
@given(
    st.one_of(st.just(_HEADER), st.text(alphabet="q0123_degamboy,", max_size=60)),
    st.text(alphabet='0123456789.,-+einfa "\n\r\t;x\ufeff', max_size=120),
)
def test_any_readings_text_is_read_or_refused(boom, header, body):
    """Whatever the CSV holds, the reader and the fit give a result or a BoomkitError."""
    _read_or_refuse(boom, header + "\n" + body)


@settings(max_examples=40, deadline=None)
@given(
    st.lists(
        st.floats(allow_nan=False, allow_infinity=False, min_value=-1e300, max_value=1e300),
        min_size=18,
        max_size=18,
    )
)
def test_any_reading_values_are_fitted_or_refused(boom, values):
    """Any finite readings at two valid poses: a fit, or a refusal (never an overflow)."""
    import warnings

    rows = [
        ",".join(repr(float(v)) for v in [*np.degrees(q), *values[9 * k : 9 * k + 9]])
        for k, q in enumerate(POSES[:2])
    ]
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # an overflow warning would be a line on stderr
        result = _read_or_refuse(boom, _HEADER + "\n" + "\n".join(rows) + "\n")
    if isinstance(result, boomkit.Calibration):
        assert np.all(np.abs(result.reading_residuals) < math.radians(20))
