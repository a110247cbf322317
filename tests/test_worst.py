"""The worst case over the joint ranges, searched: against dense grids, the sample, the CLI."""

from __future__ import annotations

import json

import numpy as np
import pytest
from checks import run_cli as run
from conftest import BOOM_URDF, ROOT
from hypothesis import given, settings
from hypothesis import strategies as st

import boomkit
from boomkit.errors import ArgumentError
from boomkit.worst import KINDS, Leaders, QuantityError, halton, quantity, search

BOOM = str(BOOM_URDF)
#: The 36 m boom as bundled before issue 19 (uniform, moment-driven): its worst case is
#: the extended horizontal pose, which the tests know in closed form.
BOOM_36 = ROOT / "tests" / "data" / "legacy" / "boom_36m_4r_uniform.urdf"


@pytest.fixture(scope="module")
def boom36() -> boomkit.Boom:
    return boomkit.load(BOOM_36)


def _grid(boom: boomkit.Boom, points: int) -> np.ndarray:
    """A dense grid over every joint but the slew (held at 0), `points` values each."""
    axes = [np.zeros(1)] + [
        np.linspace(lo, hi, points) for lo, hi in zip(boom.lower[1:], boom.upper[1:], strict=True)
    ]
    mesh = np.meshgrid(*axes, indexing="ij")
    return np.stack([m.reshape(-1) for m in mesh], axis=1)


@pytest.mark.parametrize("name", ["24m", "36m"])
def test_slew_does_not_change_deviation_or_luffing_torques_under_gravity(boom, boom36, name):
    """Under gravity alone the slew turns the boom about the vertical: the grid may fix it.

    What lets the dense grids below leave the slew out (one dimension fewer).
    """
    b = boom if name == "24m" else boom36
    engine = b.engine()
    q = np.random.default_rng(1).uniform(b.lower, b.upper, size=(200, len(b.lower)))
    turned = q.copy()
    turned[:, 0] = np.random.default_rng(2).uniform(b.lower[0], b.upper[0], size=200)
    a, t = engine.evaluate(q), engine.evaluate(turned)
    np.testing.assert_allclose(t.deviation, a.deviation, rtol=1e-12, atol=1e-15)
    np.testing.assert_allclose(t.static_torque[:, 1:], a.static_torque[:, 1:], rtol=1e-9, atol=1e-6)


@pytest.mark.parametrize(
    ("name", "points", "of"),
    [
        ("24m", 20, "deviation"),
        ("24m", 20, "torque:j1"),
        ("24m", 20, "torque:j2"),
        ("36m", 12, "deviation"),
        ("36m", 12, "torque:j2"),
    ],
)
def test_worst_finds_at_least_the_dense_grids_maximum(boom, boom36, name, points, of):
    """The search beats (or meets) a dense grid over the non-slew joints (20³, 12⁴ poses)."""
    b = boom if name == "24m" else boom36
    grid = _grid(b, points)
    engine = b.engine()
    what = quantity(b, of)
    on_grid = what.values(engine, grid, engine.evaluate(grid)).max()
    found = b.worst(of)
    assert found.value >= on_grid * (1 - 1e-12), (found.value, on_grid)
    assert found.value >= found.sample_value
    # The pose is one within the ranges, and gives the value reported.
    assert np.all(found.q >= b.lower) and np.all(found.q <= b.upper)
    again = what.values(engine, found.q[None], engine.evaluate(found.q[None]))[0]
    assert again == pytest.approx(found.value, rel=1e-12)


@pytest.mark.parametrize("name", ["24m", "36m"])
def test_worst_deviation_is_the_extended_horizontal_pose_to_a_millionth(boom, boom36, name):
    """Fully extended and horizontal is the largest sag: the search finds that value.

    The very top lies a hair off it (the last link tilted about 0.1° up, 1e-6 higher:
    the deflected tip's own rotation), so the search's value is at least the extended
    pose's, and within 1e-5 of it; the first joints are at their limits there.
    """
    b = boom if name == "24m" else boom36
    extended = np.zeros(len(b.joint_names))
    sag = b.pose(extended).deviation
    found = b.worst("deviation")
    assert sag * (1 - 1e-12) <= found.value <= sag * (1 + 1e-5)
    np.testing.assert_allclose(np.degrees(found.q[1:]), 0.0, atol=0.5)
    assert found.at_limit and not found.interior
    # The random study of the issue falls short of it.
    assert found.sample_value < found.value


def test_worst_is_deterministic_given_its_seed_and_never_below_its_sample(boom):
    """The same seed gives the same answer; another seed another sample, the same top."""
    a, b = boom.worst("torque:j1", seed=3), boom.worst("torque:j1", seed=3)
    da, db = a.to_dict(), b.to_dict()
    da["search"].pop("seconds"), db["search"].pop("seconds")  # type: ignore[attr-defined]
    assert da == db
    c = boom.worst("torque:j1", seed=4)
    assert c.sample_value != a.sample_value
    assert c.value == pytest.approx(a.value, rel=1e-9)


@settings(max_examples=6, deadline=None)
@given(
    seed=st.integers(0, 2**31),
    samples=st.integers(1, 64),
    starts=st.integers(1, 4),
    of=st.sampled_from(["deviation", "torque:j2", "torque:j3", "residual:paper"]),
)
def test_worst_is_never_below_the_best_of_its_sample(boom, seed, samples, starts, of):
    """Whatever the sample, the answer is at least its best pose's value, and within range."""
    found = boom.worst(of, samples=samples, starts=starts, seed=seed)
    assert found.value >= found.sample_value
    assert found.samples == samples and 1 <= found.starts <= min(starts, samples)
    assert found.evaluations >= samples
    assert np.all(found.q >= boom.lower) and np.all(found.q <= boom.upper)


def test_search_of_several_quantities_at_once_equals_one_at_a_time(boom):
    """The quantities share the engine's batch calls but not their answers."""
    engine = boom.engine(boomkit.Load(payload=200.0))
    names = ["deviation", "torque:j1", "residual:paper"]
    together = search(engine, [quantity(boom, n) for n in names], boom.joint_names, 512, 3)
    for name, worst in zip(names, together, strict=True):
        (alone,) = search(engine, [quantity(boom, name)], boom.joint_names, 512, 3)
        assert worst.quantity == name and worst.value == pytest.approx(alone.value, rel=1e-12)


def test_known_poses_join_the_sample(boom):
    """A caller's own poses (a sweep's) are a sample the search starts from."""
    engine = boom.engine()
    what = [quantity(boom, "deviation")]
    q = np.random.default_rng(0).uniform(boom.lower, boom.upper, size=(300, 4))
    leaders = Leaders(1, keep=8)
    for part in (q[:100], q[100:]):
        leaders.add(part, engine.evaluate(part).deviation[:, None])
    assert leaders.count == 300 and leaders.q is not None and leaders.q.shape == (8, 4)
    (found,) = search(engine, what, boom.joint_names, 0, 2, known=leaders)
    assert found.samples == 300
    assert found.sample_value == pytest.approx(engine.evaluate(q).deviation.max(), rel=1e-15)
    assert found.value >= found.sample_value


def test_halton_points_fill_the_unit_cube_evenly_and_are_seeded():
    """The quasi-random sample: in [0, 1), each dimension evenly filled, seeded."""
    points = halton(4096, 5, 7)
    assert points.shape == (4096, 5) and points.min() >= 0 and points.max() < 1
    counts = np.stack([np.histogram(points[:, j], bins=16, range=(0, 1))[0] for j in range(5)])
    assert np.all(np.abs(counts - 256) <= 3)  # a random draw strays by about ±16
    np.testing.assert_array_equal(points, halton(4096, 5, 7))
    assert not np.array_equal(points, halton(4096, 5, 8))


def test_the_quantities_are_one_registry():
    """Each kind of --of is one entry, every one of them searchable."""
    assert set(KINDS) == {"deviation", "residual", "torque", "utilisation"}
    assert all(k.make is not None for k in KINDS.values())


@pytest.mark.parametrize(
    ("of", "words"),
    [
        ("sag", "unknown quantity; use deviation, residual:METHOD (exact|paper), torque:JOINT"),
        ("torque:j9", "unknown joint 'j9'; the joints are slew, j1, j2, j3"),
        ("torque:q4", "unknown joint 'q4'"),
        ("torque", "torque needs a joint: torque:slew"),
        ("residual:none", "unknown method 'none'; the methods are exact, paper"),
        ("deviation:boom1", "deviation takes no ':boom1'"),
        ("utilisation:boom1", "link 'boom1' gives no section modulus W and no yield strength f_y"),
        ("utilisation:nope", "unknown link 'nope'; the links are boom1, boom2, boom3"),
    ],
)
def test_an_unknown_quantity_is_one_line_naming_the_valid_ones(boom, capsys, of, words):
    """Unknown kind, joint or method, or a kind not supported yet: QuantityError; CLI: status 2."""
    with pytest.raises(QuantityError, match="use deviation"):
        boom.worst(of)
    code, out, err = run(capsys, "worst", BOOM, "--of", of)
    assert code == 2 and out == "" and err.count("\n") == 1 and words in err, err
    assert err.startswith("boomkit: error: --of ")


@pytest.mark.parametrize(
    "argv",
    [["--samples", "0"], ["--samples", "x"], ["--starts", "0"], ["--seed", "-1"],
     ["--theory", "third"]],
)  # fmt: skip
def test_bad_search_options_are_one_line_and_status_2(capsys, argv):
    """A bad count, seed or theory: argparse's one line, nothing on stdout."""
    code, out, err = run(capsys, "worst", BOOM, *argv)
    assert code == 2 and out == "" and err.count("\n") == 1, err


@pytest.mark.parametrize(
    ("options", "argument"),
    [({"samples": 0}, "samples"), ({"starts": 1.5}, "starts"), ({"seed": -1}, "seed"),
     ({"samples": 10**9}, "samples"), ({"of": 3}, "of")],
)  # fmt: skip
def test_boom_worst_refuses_bad_arguments(boom, options, argument):
    """The Python API names the argument and what it takes."""
    with pytest.raises(ArgumentError, match=f"{argument}="):
        boom.worst(**options)


def test_worst_prints_the_pose_in_degrees_and_how_it_was_found(capsys):
    """The human output: the pose in degrees, the value in mm, the sample and the search."""
    code, out, err = run(capsys, "worst", BOOM, "--samples", "1024")
    assert code == 0 and err == ""
    lines = out.splitlines()
    assert lines[0] == (
        "boom_24m_3r.urdf: the largest endpoint deviation |deflected − rigid| over the joint ranges"
    )
    j1 = next(line for line in lines if line.startswith("j1 "))
    assert "0.0000°" in j1 and j1.endswith("at a limit")
    value = next(line for line in lines if line.startswith("deviation: "))
    assert value.startswith("deviation: 190.54") and value.endswith(" mm")
    assert any(line.startswith("best of the sample: ") for line in lines)
    how = lines[-1]
    assert how.startswith("found from 1,024 quasi-random poses (seed 0), then 6 starts refined")
    assert "evaluations in" in how and how.endswith("at the limit of j1, j2")


def test_worst_json_is_si_with_units_in_its_keys(capsys):
    """`--json`: radians and the value's unit in the key names; the sample and the search."""
    code, out, err = run(
        capsys, "worst", BOOM, "--of", "torque:j1", "--payload", "200", "--json", "--samples", "512"
    )
    data = json.loads(out)
    assert code == 0 and err == ""
    assert data["of"] == "torque:j1" and data["value_Nm"] > data["sample"]["best_value_Nm"] * 0.999
    assert len(data["q_rad"]) == 4 and abs(data["q_rad"][1]) < 1e-9  # j1 at its lower limit
    assert data["at_limit"] and data["interior"] is False and "payload 200 kg" in data["load"]
    assert data["sample"]["poses"] == 512 and data["search"]["evaluations"] > 512
    assert set(data["search"]) == {"starts", "iterations", "evaluations", "seconds"}
    # The same as the Python API's.
    found = boomkit.load(BOOM).worst("torque:j1", boomkit.Load(payload=200.0), samples=512)
    assert data["value_Nm"] == pytest.approx(found.value, rel=1e-12)


def test_worst_in_second_order_is_at_least_the_linear_sag(boom):
    """Second order (equilibrium on the bent boom) sags more at the extended pose."""
    linear = boom.worst("deviation", samples=256, starts=2)
    second = boom.worst("deviation", samples=256, starts=2, theory="second-order")
    assert second.theory == "second-order" and second.value > linear.value


def test_an_implausible_sample_is_refused_as_a_unit_slip(boom):
    """A density in g/cm³ sags the boom beyond a quarter of its length: refused, not a max."""
    with pytest.raises(boomkit.ImplausibleDeflection):
        boom.worst("deviation", boomkit.Load(density=7.85e6), samples=64, starts=1)
    found = boom.worst(
        "deviation", boomkit.Load(density=7.85e6), samples=64, starts=1,
        allow_large_deflection=True,
    )  # fmt: skip
    assert found.value > 5.0


@pytest.mark.parametrize(
    ("argv", "words"),
    [
        (["nope.urdf"], "nope.urdf: no such file"),
        ([BOOM, "--frame", "nope"], "no frame named 'nope'"),
        ([BOOM, "--payload", "-1"], "payload must be a mass ≥ 0 in kg"),
        ([BOOM, "--beams", "/dev/null"], "/dev/null: not a regular file"),
    ],
)
def test_worst_bad_input_is_one_line_and_status_2(capsys, argv, words):
    """The refusals every command makes: one line naming the input, nothing on stdout."""
    code, out, err = run(capsys, "worst", *argv)
    assert code == 2 and out == "" and err.count("\n") == 1 and words in err, err


def test_worst_utilisation_is_a_pose_s_own_and_beats_the_sample(tmp_path, capsys):
    """`--of utilisation:LINK`: the largest σ/f_y found is the pose's own, ≥ a study's."""
    from stressed_boom import stressed_urdf

    urdf = stressed_urdf(tmp_path)
    stressed = boomkit.load(urdf)
    load = boomkit.Load(density=7000, wind_pressure=150)
    worst = stressed.worst("utilisation:boom2", load=load, samples=512)
    state = stressed.pose(worst.q, load=load)
    assert worst.value == pytest.approx(state.link("boom2").utilisation, rel=1e-12)
    rng = np.random.default_rng(4)
    q = rng.uniform(stressed.lower, stressed.upper, (2000, 4))
    arrays, _ = stressed.study(q, load=load, methods=(), utilisation=True)
    assert worst.value >= arrays.utilisation[:, 1].max()
    assert worst.unit == "1" and worst.to_dict()["value_ratio"] == worst.value
    code, out, err = run(capsys, "worst", str(urdf), "--of", "utilisation:boom2", "--json")
    assert code == 0 and json.loads(out)["value_ratio"] > 0
    # A link with W but no f_y: the one line names what is missing.
    bare_dir = tmp_path / "bare"
    bare_dir.mkdir()
    bare = stressed_urdf(bare_dir, f_y=None)
    code, out, err = run(capsys, "worst", str(bare), "--of", "utilisation:boom1")
    assert code == 2 and out == "" and err.count("\n") == 1
    assert "link 'boom1' gives no yield strength f_y in its <beam>" in err
