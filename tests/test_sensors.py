"""Simulated inclinometers and the paper's methods ①②③."""

from __future__ import annotations

import numpy as np
import pytest

import boomkit
from boomkit.compensation import compensate
from boomkit.sensors import (
    Inclinometers,
    SensorLayoutError,
    SensorSource,
    estimate,
    fit_slope,
    read,
)

POSES = [(0, 5, -5, 35), (0, 53, -73, -49), (45, 21, -141, -7), (-90, 85, -39, 35)]


@pytest.mark.parametrize("pose", POSES)
@pytest.mark.parametrize("load", [None, boomkit.Load(density=13959), boomkit.Load(payload=300)])
def test_noise_free_fit_recovers_each_links_tip_deflection(boom, pose, load):
    """Method ③ without noise gives every link's −v(L)/L within 0.1 % (the slope is a cubic)."""
    state = boom.pose(np.radians(pose), load=load)
    for item, readings in zip(state.links, read(boom, state, Inclinometers()), strict=True):
        e = estimate(item, readings)
        assert e.fit == pytest.approx(e.model, rel=1e-3)
        assert e.eq24 == pytest.approx(e.model, rel=1e-3)
        assert e.laser == e.model


def test_fit_recovers_a_cubic_from_five_sensors_by_least_squares():
    """The cubic tan γ = k₁x³ + k₂x² + k₃x is recovered exactly from five sensors."""
    k = np.array([2e-6, -3e-5, 4e-4])
    x = np.array([1.0, 2.5, 4.0, 6.0, 8.0])
    gamma = np.arctan(k[0] * x**3 + k[1] * x**2 + k[2] * x)
    np.testing.assert_allclose(fit_slope(x, gamma, 8.0), k, rtol=1e-10)


def test_readings_are_absolute_inclinations_carried_by_the_proximal_links(boom):
    """A link's reference sensor reads the angle its joint sits at, bent proximal links included."""
    q = np.radians([0, 30, -50, 20])
    state = boom.pose(q)
    r1, r2, r3 = read(boom, state, Inclinometers())
    l1, l2, _ = state.links
    assert r1.reference == pytest.approx(q[1], abs=1e-12)  # boom1 is clamped at the base
    assert r1.tip_angle == pytest.approx(q[1] + l1.tip_rotation, abs=1e-12)
    assert r2.reference == pytest.approx(q[1] + q[2] + l1.tip_rotation, abs=1e-12)
    assert r3.reference == pytest.approx(q[1:].sum() + l1.tip_rotation + l2.tip_rotation, abs=1e-12)
    assert np.all(r1.gamma < 0)  # a sagging link turns down


def test_bias_offsets_every_measuring_sensor(boom):
    """A bias B shifts every γ by B (the reference is the datum)."""
    state = boom.pose(np.radians([0, 30, -50, 20]))
    plain = read(boom, state, Inclinometers())
    layout = Inclinometers(bias_deg=0.05)
    biased = read(boom, state, layout, layout.draw(None, 3))
    for a, b in zip(plain, biased, strict=True):
        np.testing.assert_allclose(b.gamma - a.gamma, np.radians(0.05), rtol=1e-12)


def test_noise_is_reproducible_with_a_seed(boom):
    """The same seed gives the same sensor-based residuals; another seed, others."""
    q = np.radians([0, 5, -5, 35])
    layout = Inclinometers(noise_deg=0.01)

    def residuals(seed: int) -> list[float]:
        rng = np.random.default_rng(seed)
        return [
            compensate(boom, q, "paper", source=SensorSource(layout, layout.draw(rng, 3))).residual
            for _ in range(5)
        ]

    assert residuals(3) == residuals(3)
    assert residuals(3) != residuals(4)


def test_noise_degrades_sensor_compensation(boom):
    """With 0.01° sensors the sensor-based exact residual is millimetres, not micrometres."""
    q = np.radians([0, 5, -5, 35])
    layout = Inclinometers(noise_deg=0.01)
    rng = np.random.default_rng(0)
    res = [
        compensate(boom, q, "exact", source=SensorSource(layout, layout.draw(rng, 3))).residual
        for _ in range(20)
    ]
    assert 1e-4 < np.mean(res) < 0.03


@pytest.mark.parametrize(
    ("fractions", "message"),
    [
        ((0.5, 1.0), "needs at least 3 sensors"),
        ((0.0, 0.5, 1.0), "a sensor at x = 0 coincides with the reference"),
        ((0.5, 0.5, 1.0), "two sensors share one position"),
        ((0.5, 0.5001, 0.5002), "ill-conditioned"),
        ((0.5, 0.8, 1.2), "fractions in (0, 1]"),
    ],
)
def test_layout_raises_if_it_cannot_determine_the_fit(fractions, message):
    """Singular or ill-conditioned layouts are refused, naming the layout."""
    with pytest.raises(SensorLayoutError, match="inclinometer layout at fractions") as err:
        Inclinometers(fractions=fractions)
    assert message in str(err.value)


def test_read_raises_if_joint_axis_is_not_horizontal(write_urdf, cantilever_urdf):
    """A link on a vertical joint axis has no inclination to measure."""
    body = cantilever_urdf().replace('<axis xyz="0 -1 0"/>', '<axis xyz="0 0 1"/>')
    boom = boomkit.load(write_urdf(body))
    state = boom.pose([0.2])
    with pytest.raises(boomkit.BoomkitError, match="need a horizontal joint axis"):
        read(boom, state, Inclinometers())


def test_a_link_along_180_degrees_reads_its_own_bending_not_a_turn(boom):
    """A link pointing back horizontally reads its bending, not that minus a turn.

    boom2 at j2 = −180° read γ = −359.8° in study --sensors; every reading stays within
    half a turn of its reference, continuous across the cut of arctan2.
    """
    from boomkit.sensors import inclinations

    engine = boom.engine()
    q = np.radians([(0, 0, -180, 0), (0, 0, -179.9, 0), (0, 1, -180, 0)])
    state = engine.evaluate(q, sensor_fractions=Inclinometers().fractions)
    reference, angles, tip = inclinations(engine, state)
    gamma = np.degrees(angles - reference[..., None])
    assert np.all(np.abs(gamma) < 1.0), gamma
    np.testing.assert_allclose(gamma[0], gamma[1], atol=1e-3)
    assert np.all(np.abs(np.degrees(tip - reference)) < 1.0)


def test_a_bias_has_either_sign_and_a_noise_is_a_standard_deviation(boom):
    """A mounting offset of −0.01° is a bias like +0.01°.

    An infinite one, or a negative noise, is refused with the unit and what is valid.
    """
    assert Inclinometers(bias_deg=-0.01).bias_deg == -0.01
    with pytest.raises(boomkit.BoomkitError, match=r"finite offset in degrees \(either sign\)"):
        Inclinometers(bias_deg=float("inf"))
    with pytest.raises(boomkit.BoomkitError, match="standard deviation ≥ 0 in degrees"):
        Inclinometers(noise_deg=-1.0)


@pytest.mark.parametrize(
    ("argv", "words"),
    [
        (["--bias-deg", "inf"], "argument --bias-deg: 'inf' is no mounting offset"),
        (["--noise-deg", "-1"], "argument --noise-deg: '-1' is no standard deviation"),
    ],
)
def test_sensors_options_are_named_in_their_unit(boom, capsys, argv, words):
    """`sensors --bias-deg inf`: one line naming the option as given, status 2."""
    from boomkit.cli import main

    with pytest.raises(SystemExit) as exit_:
        main(["sensors", str(boom.urdf_path), "--q", "0", "5", "-5", "35", *argv])
    err = capsys.readouterr().err
    assert exit_.value.code == 2 and words in err and len(err.strip().splitlines()) == 1
    assert (
        main(["sensors", str(boom.urdf_path), "--q", "0", "5", "-5", "35", "--bias-deg", "-0.01"])
        == 0
    )
    assert "bias -0.01°" in capsys.readouterr().out
