"""A state's measures: its deviations, largest own tip rotations and boom lengths."""

from __future__ import annotations

from pathlib import Path

import numpy as np

import boomkit
from boomkit import _kernels


def numpys(er, ed, rv, spans):
    """The measures as numpy's norm, max and sum give them."""
    deviation = np.sqrt(np.add.reduce((ed - er) ** 2, axis=1))
    if rv.shape[1] == 0:
        return deviation, np.zeros(er.shape[0]), np.full(er.shape[0], np.inf)
    rotation = np.sqrt(np.add.reduce(rv * rv, axis=2)).max(axis=1)
    return deviation, rotation, spans.sum(axis=1)


def measures(er, ed, rv, spans):
    n = er.shape[0]
    out = np.empty(n), np.empty(n), np.empty(n)
    _kernels.measures(er, ed, rv, spans, 0.25, 0.3, *out, np.empty(n, dtype=bool))
    return out


def test_measures_are_numpys_norms_maxima_and_sums_bit_for_bit():
    """For 0–6 links and batches of 1–700 poses, NaN where a rotation is NaN."""
    rng = np.random.default_rng(12)
    for links in (0, 1, 3, 6):
        for n in (1, 5, 700):
            er, ed = rng.normal(size=(n, 3)) * 20, rng.normal(size=(n, 3)) * 20
            rv = rng.normal(size=(n, links, 3)) * 1e-2
            spans = rng.uniform(1.0, 12.0, (n, links))
            if links:
                rv[::7, -1, 1] = np.nan
            got, want = measures(er, ed, rv, spans), numpys(er, ed, rv, spans)
            for a, b in zip(got, want, strict=True):
                np.testing.assert_array_equal(a.view(np.uint64), b.view(np.uint64))


def test_the_state_reads_its_measures_from_the_kernel(boom):
    """A state's deviation, largest rotation and boom length, as numpy computes them."""
    rng = np.random.default_rng(13)
    q = rng.uniform(np.maximum(boom.lower, -1.0), np.minimum(boom.upper, 1.0), (50, 4))
    state = boom.engine().evaluate(q)
    want = numpys(
        state.endpoint_rigid, state.endpoint_deflected, state.tip_rotation_vector, state.spans
    )
    got = (state.deviation, state.largest_rotation, state.boom_length)
    for a, b in zip(got, want, strict=True):
        np.testing.assert_array_equal(a, b)


def numpys_rule(deviation, rotation, length, fraction, limit):
    """The implausible-deflection rule written out in numpy."""
    return (
        (deviation > fraction * length)
        | (rotation > limit)
        | ~np.isfinite(deviation)
        | ~np.isfinite(rotation)
    )


def test_the_kernels_implausible_poses_are_the_rule_written_out():
    """Beyond the fraction or the rotation, or not finite: on both sides of each limit."""
    rng = np.random.default_rng(14)
    for links in (0, 1, 3):
        n = 400
        er = rng.normal(size=(n, 3))
        ed = er + rng.normal(size=(n, 3)) * rng.choice([0.1, 3.0, 30.0], (n, 1))
        rv = rng.normal(size=(n, links, 3)) * rng.choice([0.01, 0.2, 0.5], (n, 1, 1))
        spans = rng.uniform(1.0, 12.0, (n, links))
        if links:
            rv[::9, 0, 2] = np.nan
            rv[4::11, -1, 0] = np.inf
        ed[5::13, 1] = np.inf
        ed[6::17, 2] = np.nan
        out = np.empty(n), np.empty(n), np.empty(n)
        beyond = np.empty(n, dtype=bool)
        _kernels.measures(er, ed, rv, spans, 0.25, 0.3, *out, beyond)
        want = numpys_rule(*out, 0.25, 0.3)
        assert want.any() and not want.all()
        np.testing.assert_array_equal(beyond, want)


def test_an_evaluations_implausible_poses_are_its_states(boom):
    """Engine.implausible of an evaluation: the state's own, soft links and cylinders too."""
    rng = np.random.default_rng(15)
    bundled_36m = boomkit.load(Path(__file__).parents[1] / "urdf" / "boom_36m_4r.urdf")
    for b, load in ((boom, boomkit.Load(density=7.0e5)), (bundled_36m, None)):
        engine = b.engine(load)
        q = rng.uniform(b.lower, b.upper, (60, len(b.joint_names)))
        ev = engine.evaluation(q)
        want = engine.batch_state(ev, False).implausible()
        np.testing.assert_array_equal(engine.implausible(ev), want)
    assert want.dtype == bool


def test_a_pose_states_link_loads_are_read_when_asked_and_survive_a_pickle(boom):
    """Each link's load is its batch's pose load (at), made on first read, kept in pickles."""
    import pickle

    q = boom.mid_range_pose()
    pose = boom.pose(q)
    state = boom.engine().evaluate(q[None], all_frames=True)
    for k, link in enumerate(pose.links):
        assert "load" not in link.__dict__
        want = state.loads[k].at(0)
        for name in ("q_root", "q_tip", "forces", "force_positions", "moments", "ramps"):
            np.testing.assert_array_equal(getattr(link.load, name), getattr(want, name))
        assert link.load is link.load  # made once
        assert repr(link).startswith("LinkDeflection(name=")
    fresh = boom.pose(q)
    again = pickle.loads(pickle.dumps(fresh))
    for k, link in enumerate(again.links):
        np.testing.assert_array_equal(link.load.forces, pose.links[k].load.forces)
        assert "_load_at" not in link.__dict__
