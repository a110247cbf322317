"""Compensation: exact Newton on the deflected chain, the paper's method, joint limits."""

from __future__ import annotations

import itertools

import numpy as np
import pytest

import boomkit
from boomkit.compensation import compensate
from boomkit.sensors import Inclinometers, SensorSource

PAPER_GRID = list(
    itertools.product(
        [5, 21, 37, 53, 69, 85], [-175, -141, -107, -73, -39, -5], [-175, -133, -91, -49, -7, 35]
    )
)


@pytest.mark.parametrize("density", [7000, 13959, 19646])
def test_exact_leaves_under_a_micrometre_on_the_paper_grid(boom, density):
    """Over the 216-pose grid, exact compensation leaves < 0.1 mm (in fact < 1 µm) in ≤ 6 steps."""
    load = boomkit.Load(density=density)
    for pose in PAPER_GRID:
        comp = compensate(boom, np.radians((0, *pose)), "exact", load=load)
        assert comp.limited == (), pose  # no joint limit intervenes on this grid
        assert comp.residual < 1e-6, pose
        assert comp.orientation_residual < 1e-8, pose
        assert comp.unmet == ()
        assert comp.iterations in range(1, 7), pose


@pytest.mark.parametrize("density", [7000, 8272, 11116, 13959, 16803, 19646])
def test_paper_method_leaves_about_a_fifth_at_every_density(boom, density):
    """At (5°, −5°, 35°) the paper's method leaves about 20 % of the deviation, as it reports."""
    q = np.radians([0, 5, -5, 35])
    load = boomkit.Load(density=density)
    deviation = boom.pose(q, load=load).deviation
    comp = compensate(boom, q, "paper", load=load)
    assert 0.15 < comp.residual / deviation < 0.25
    if density == 7000:
        assert 0.170 < deviation < 0.190 and comp.residual < 0.050  # paper: 177 mm → < 50 mm


@pytest.mark.parametrize("density", [7000, 11116, 19646])
def test_paper_method_leaves_tens_of_millimetres_on_extended_poses(boom, density):
    """On extended poses the paper leaves 10–35 % at every density, 10–50 mm at 7000 kg/m³."""
    load = boomkit.Load(density=density)
    for t1, t3 in itertools.product([5, 21], [-49, -7, 35]):
        q = np.radians([0, t1, -5, t3])
        comp = compensate(boom, q, "paper", load=load)
        assert 0.10 < comp.residual / boom.pose(q, load=load).deviation < 0.35, (t1, t3)
        if density == 7000:
            assert 0.010 < comp.residual < 0.050, (t1, t3)


def test_paper_dq_is_w_over_l_of_each_link(boom):
    """The paper's Δθᵢ equals −vᵢ(L)/Lᵢ, the link's own cantilever tip deflection over its span."""
    q = np.radians([20, 30, -60, 10])
    state = boom.pose(q)
    comp = compensate(boom, q, "paper")
    for item in state.links:
        own = np.linalg.norm(item.elastic_tip_displacement)
        assert comp.dq[item.joint_id - 1] == pytest.approx(own / item.length, rel=1e-3)
    assert abs(comp.dq[0]) < 1e-12 and comp.iterations == 1  # no side load: no slew, to round-off


def test_single_link_paper_angle_is_qL3_over_8EI(write_urdf, cantilever_urdf):
    """One horizontal link: Δθ = w/L = qL³/(8EI)."""
    mass, length, ei = 40.0, 3.0, 2.0e5
    boom = boomkit.load(write_urdf(cantilever_urdf(f'EI="{ei}"', mass, length)))
    comp = compensate(boom, [0.0], "paper")
    q = mass * 9.81 / length
    assert comp.dq[0] == pytest.approx(q * length**3 / (8 * ei), rel=1e-12)


def test_none_leaves_the_deviation(boom):
    """Method none commands the target: its residual is the deviation."""
    q = np.radians([0, 37, -5, 35])
    comp = compensate(boom, q, "none")
    assert comp.residual == pytest.approx(boom.pose(q).deviation, rel=1e-12)
    assert np.all(comp.dq == 0) and comp.iterations == 0


def test_exact_clamps_at_a_joint_limit_and_says_what_is_unmet(boom):
    """At θ3 = 40° (its upper limit) j3 is clamped; the others still meet the position."""
    comp = compensate(boom, np.radians([0, 5, -5, 40]), "exact")
    assert comp.limited == ("j3",)
    assert comp.q_command[3] == pytest.approx(np.radians(40))
    assert comp.residual < 1e-6
    assert comp.unmet == ("orientation",) and comp.orientation_residual > 1e-4


def test_a_clamped_exact_command_is_never_worse_than_none(boom):
    """At a joint limit, exact compensation never leaves more than the deviation itself.

    At (171.9°, 0.65°, 0°, −112.6°) with 200 kg, j2 at its limit: the Newton step clamped
    j1 and j2 together as if both had moved on, and ended 323 mm off where doing nothing
    leaves 123 mm (``boomkit worst --of residual:exact`` found it). The joint that meets
    its limit first stops, and the others' step is solved again: the target is met.
    """
    load = boomkit.Load(payload=200.0)
    q = np.radians([171.9146, 0.6547, 0.0, -112.5521])
    deviation = boom.pose(q, load=load).deviation
    comp = compensate(boom, q, "exact", load=load)
    assert deviation > 0.1 and comp.residual < 1e-6 and "j2" in comp.limited
    # Over random poses near the limits: never worse than no compensation.
    rng = np.random.default_rng(7)
    span = boom.upper - boom.lower
    poses = boom.lower + span * rng.choice([0.0, 0.01, 0.5, 0.99, 1.0], size=(300, 4))
    poses[:, 0] = rng.uniform(-np.pi, np.pi, 300)
    arrays, comps = boom.study(poses, load=load, methods=("exact",))
    clamped = comps["exact"].limited.any(axis=1)
    assert clamped.sum() > 50
    assert np.all(comps["exact"].residual <= arrays.deviation + 1e-7)


def test_frozen_deflection_jacobian_is_within_two_percent_of_finite_differences(boom):
    """The Jacobian of the deflected chain is off the full one by ~deviation/length."""
    q = np.radians([0, 5, -5, 35])
    engine = boom.engine()
    jac = engine.jacobian(engine.evaluate(q[None]))[0, :3]
    h = 1e-6
    fd = np.column_stack(
        [
            (boom.pose(q + h * e).endpoint_deflected - boom.pose(q - h * e).endpoint_deflected)
            / (2 * h)
            for e in np.eye(4)
        ]
    )
    error = np.linalg.norm(jac - fd) / np.linalg.norm(fd)
    assert 1e-4 < error < 0.02  # not exact (the deflection changes with q), but close


@pytest.mark.parametrize("pose", [(0, 5, -5, 35), (30, 53, -73, -49), (0, 21, -107, -91)])
def test_noise_free_sensor_exact_matches_model_within_0_1_mm(boom, pose):
    """Exact compensation fed by noise-free inclinometers (method ③) matches the model's."""
    q = np.radians(pose)
    model = compensate(boom, q, "exact")
    sensed = compensate(boom, q, "exact", source=SensorSource(Inclinometers()))
    assert sensed.source == "sensors"
    assert sensed.residual < 1e-4
    assert np.linalg.norm(sensed.endpoint_compensated - model.endpoint_compensated) < 1e-4


def test_compensate_raises_if_method_is_unknown(boom):
    """An unknown method names the valid ones."""
    with pytest.raises(boomkit.BoomkitError, match="use one of exact, paper, none"):
        compensate(boom, np.zeros(4), "magic")


def test_a_two_section_boom_has_no_orientation_task(tmp_path, capsys):
    """With three joints the position takes them all: no 'not met: orientation', said plainly."""
    from conftest import DATA

    from boomkit.cli import main

    urdf = tmp_path / "two.urdf"
    assert main(["make-urdf", str(DATA / "two_section.toml"), "-o", str(urdf)]) == 0
    boom = boomkit.load(urdf)
    comp = compensate(boom, np.radians([0, 30, -40]))
    assert comp.unmet == () and not comp.orientation_task and comp.residual < 1e-6
    capsys.readouterr()
    assert main(["pose", str(urdf), "--q", "0", "30", "-40"]) == 0
    out = capsys.readouterr().out
    assert "not met" not in out and "position only: the 3 joints" in out
