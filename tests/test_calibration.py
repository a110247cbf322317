"""Stiffness calibration from measured endpoint deviations."""

from __future__ import annotations

import json

import numpy as np
import pytest

import boomkit
from boomkit.calibration import (
    Measurements,
    calibrate,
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
