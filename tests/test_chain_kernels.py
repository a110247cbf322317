"""The deflected chain's kernels (boomkit/_chain.c) against their documented sums.

Each kernel is held to the sums its comment writes out, computed here with numpy's
elementwise operations (IEEE products and sums in the same order, libm's sin and cos
through :mod:`math`) bit for bit, and to closed forms and Pinocchio; one pose to the
batch bit for bit; bad input to a clear TypeError or ValueError.
"""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin
import pytest
from checks import compose_sums
from conftest import ROOT

import boomkit
from boomkit import _chain
from boomkit.deflection import section_placements

BITS = np.int64


def _same(a: np.ndarray, b: np.ndarray) -> None:
    assert a.shape == b.shape
    assert np.array_equal(np.ascontiguousarray(a).view(BITS), np.ascontiguousarray(b).view(BITS))


def _sin(t: np.ndarray) -> np.ndarray:
    return np.array([math.sin(v) for v in np.ravel(t)]).reshape(np.shape(t))


def _cos(t: np.ndarray) -> np.ndarray:
    return np.array([math.cos(v) for v in np.ravel(t)]).reshape(np.shape(t))


def _rotate(R: np.ndarray, v: np.ndarray) -> np.ndarray:
    """R v summed left to right, R (..., 3, 3), v (..., 3)."""
    return (R[..., 0] * v[..., None, 0] + R[..., 1] * v[..., None, 1]) + R[..., 2] * v[..., None, 2]


def _exp3(r: np.ndarray) -> np.ndarray:
    """The kernel's Rodrigues, entry by entry, its series below θ = 1e-8 rad."""
    x, y, z = r[..., 0], r[..., 1], r[..., 2]
    t2 = (x * x + y * y) + z * z
    small = t2 < 1e-16
    t = np.sqrt(np.where(small, 1.0, t2))
    a = np.where(small, 1.0 - t2 / 6.0, _sin(t) / t)
    b = np.where(small, 0.5 - t2 / 24.0, (1.0 - _cos(t)) / (t * t))
    c = 1.0 - b * t2
    bx, by, bz, ax, ay, az = b * x, b * y, b * z, a * x, a * y, a * z
    out = np.empty(r.shape[:-1] + (3, 3))
    out[..., 0, 0], out[..., 1, 1], out[..., 2, 2] = c + bx * x, c + by * y, c + bz * z
    out[..., 0, 1], out[..., 1, 0] = bx * y - az, bx * y + az
    out[..., 0, 2], out[..., 2, 0] = bx * z + ay, bx * z - ay
    out[..., 1, 2], out[..., 2, 1] = by * z - ax, by * z + ax
    return out


_compose = compose_sums  # compose44 of _kernels.h


def _turn(p: np.ndarray, s: np.ndarray, t: np.ndarray) -> np.ndarray:
    """The kernel's turn of placements p (n, 4, 4) by t (n,) along the subspace s."""
    p = p.copy()
    a = s[3:]
    if not a.any():
        along = (p[:, :3, 0] * s[0] + p[:, :3, 1] * s[1]) + p[:, :3, 2] * s[2]
        p[:, :3, 3] += along * t[:, None]
        return p
    unit = np.flatnonzero(np.abs(a) == 1.0)
    if unit.size:
        e = int(unit[0])
        i, j = (e + 1) % 3, (e + 2) % 3
        c, sn = _cos(t)[:, None], (_sin(t) * a[e])[:, None]
        ci, cj = p[:, :3, i].copy(), p[:, :3, j].copy()
        p[:, :3, i] = c * ci + sn * cj
        p[:, :3, j] = c * cj - sn * ci
        return p
    K = np.array([[0, -a[2], a[1]], [a[2], 0, -a[0]], [-a[1], a[0], 0]])
    K2 = np.empty((3, 3))
    for r in range(3):
        for c in range(3):
            K2[r, c] = (K[r, 0] * K[0, c] + K[r, 1] * K[1, c]) + K[r, 2] * K[2, c]
    R = p[:, :3, :3].copy()
    sn, c1 = _sin(t)[:, None], (1.0 - _cos(t))[:, None]
    for c in range(3):
        rk = (R[..., 0] * K[0, c] + R[..., 1] * K[1, c]) + R[..., 2] * K[2, c]
        rk2 = (R[..., 0] * K2[0, c] + R[..., 1] * K2[1, c]) + R[..., 2] * K2[2, c]
        p[:, :3, c] = (R[..., c] + sn * rk) + c1 * rk2
    return p


def _placements(rng: np.random.Generator, shape: tuple[int, ...]) -> np.ndarray:
    out = np.zeros(shape + (4, 4))
    out[..., :3, :3] = _exp3(rng.normal(size=shape + (3,)))
    out[..., :3, 3] = rng.normal(size=shape + (3,))
    out[..., 3, 3] = 1.0
    return out


def _i64(values) -> np.ndarray:
    return np.array(values, dtype=np.int64)


# -- sections ----------------------------------------------------------------------------


def _section_case(rng: np.random.Generator, n: int):
    """Two links' responses (one read through a strided view) and a plan over them."""
    counts = (4, 3)
    responses = []
    for s in counts:
        x = rng.uniform(0.0, 10.0, (n, s))
        disp = rng.normal(size=(n, s, 3)) * 0.05
        rot = rng.normal(size=(n, s, 3)) * 0.02
        rot[:, 0] *= 1e-10  # the series
        responses.append((x, disp, rot))
    # The second link's displacements as a slice of a wider array, as the engine's are.
    wide = np.zeros((n, 2 * counts[1] * 3))
    wide[:, : counts[1] * 3] = responses[1][1].reshape(n, -1)
    strided = wide[:, : counts[1] * 3].reshape(n, counts[1], 3)
    assert not strided.flags.c_contiguous
    responses[1] = (responses[1][0], strided, responses[1][2])
    link, site = _i64([0, 0, 1, 1, 0]), _i64([0, 2, 1, 2, 3])
    jRb = _exp3(rng.normal(size=(2, 3)))[link]
    axis = np.array([[1.0, 0, 0], [0.6, 0.8, 0]])[link]
    return responses, link, site, jRb, axis


def _sections_sums(responses, link, site, jRb, axis) -> np.ndarray:
    x = np.stack([responses[k][0][:, s] for k, s in zip(link, site, strict=True)], axis=1)
    ub = np.stack([responses[k][1][:, s] for k, s in zip(link, site, strict=True)], axis=1)
    rb = np.stack([responses[k][2][:, s] for k, s in zip(link, site, strict=True)], axis=1)
    u, r = _rotate(jRb, ub), _rotate(jRb, rb)
    out = np.zeros(x.shape + (4, 4))
    R = out[..., :3, :3] = _exp3(r)
    turned = (R[..., 0] * axis[:, None, 0] + R[..., 1] * axis[:, None, 1]) + R[..., 2] * axis[
        :, None, 2
    ]
    out[..., :3, 3] = x[..., None] * (axis - turned) + u
    out[..., 3, 3] = 1.0
    return out


def test_sections_are_their_documented_sums_bit_for_bit():
    """Every transform: u = jRb u_b, R = exp(jRb r_b), t = x (e − R e) + u, to the bit."""
    rng = np.random.default_rng(40)
    case = _section_case(rng, 7)
    out = np.empty((case[1].size, 7, 4, 4))  # transform by transform
    _chain.sections(*case, out)
    _same(out.transpose(1, 0, 2, 3), _sections_sums(*case))


def test_sections_are_pinocchios_rigid_motion_of_the_section():
    """R is Pinocchio's exp3 of the rotation; the section's own point moves by u alone."""
    rng = np.random.default_rng(41)
    responses, link, site, jRb, axis = _section_case(rng, 5)
    out = np.empty((link.size, 5, 4, 4))
    _chain.sections(responses, link, site, jRb, axis, out)
    out = out.transpose(1, 0, 2, 3)
    for i, (k, s) in enumerate(zip(link, site, strict=True)):
        x, ub, rb = (a[:, s] for a in responses[k])
        for p in range(5):
            np.testing.assert_allclose(out[p, i, :3, :3], pin.exp3(jRb[i] @ rb[p]), atol=1e-15)
            point = np.append(x[p] * axis[i], 1.0)
            moved = (out[p, i] @ point)[:3]
            np.testing.assert_allclose(moved, x[p] * axis[i] + jRb[i] @ ub[p], atol=1e-14)
            np.testing.assert_array_equal(out[p, i, 3], [0.0, 0.0, 0.0, 1.0])


def test_section_placements_is_the_kernel():
    """The public section_placements: the section's point maps to itself plus u, R = exp(r)."""
    rng = np.random.default_rng(42)
    x = rng.uniform(0.0, 8.0, (3, 4))
    u, r = rng.normal(size=(3, 4, 3)) * 0.1, rng.normal(size=(3, 4, 3)) * 0.1
    e = np.array([[0.0, 0.0, 1.0]])
    got = section_placements(e, x, u, r)
    for p in range(3):
        for s in range(4):
            np.testing.assert_allclose(got[p, s, :3, :3], pin.exp3(r[p, s]), atol=1e-15)
            expected = x[p, s] * e[0] + u[p, s]
            np.testing.assert_allclose(
                got[p, s, :3, :3] @ (x[p, s] * e[0]) + got[p, s, :3, 3], expected, atol=1e-14
            )


def test_sections_of_one_pose_are_the_batchs():
    """A pose alone gives the batch's transforms bit for bit."""
    rng = np.random.default_rng(43)
    responses, link, site, jRb, axis = _section_case(rng, 6)
    batch = np.empty((link.size, 6, 4, 4))
    _chain.sections(responses, link, site, jRb, axis, batch)
    for p in range(6):
        one = np.empty((link.size, 1, 4, 4))
        alone = [tuple(a[p : p + 1] for a in three) for three in responses]
        _chain.sections(alone, link, site, jRb, axis, one)
        _same(one[:, 0], batch[:, p])


# -- turns and the chain -------------------------------------------------------------------

SUBSPACES = {
    "about z": np.array([0, 0, 0, 0, 0, 1.0]),
    "about -y": np.array([0, 0, 0, 0, -1.0, 0]),
    "oblique": np.array([0, 0, 0, 0, 0.6, 0.8]),
    "prismatic": np.array([0.0, 0.6, 0.8, 0, 0, 0]),
}


@pytest.mark.parametrize("subspace", SUBSPACES.values(), ids=SUBSPACES.keys())
def test_turn_joint_is_its_sums_and_the_closed_form(subspace):
    """A turn is P exp(θ [a]×) (P ⊕ t s for a slide), written as the kernel's sums."""
    rng = np.random.default_rng(44)
    place = _placements(rng, (9,))
    turn = rng.normal(size=9)
    got = place.copy()
    _chain.turn_joint(got, subspace, turn)
    _same(got, _turn(place, subspace, turn))
    for p in range(9):
        motion = pin.exp6(pin.Motion(subspace * turn[p])).homogeneous
        np.testing.assert_allclose(got[p], place[p] @ motion, atol=1e-14)


def _tree(rng: np.random.Generator, n: int):
    """A tree of 7 joints (the universe first), its rigid chain and section transforms."""
    parents = _i64([0, 0, 1, 2, 2, 4, 1])
    nj = parents.size
    liMi = _placements(rng, (n, nj))
    liMi[:, 0] = np.eye(4)
    oMi = np.empty_like(liMi)
    oMi[:, 0] = np.eye(4)
    for i in range(1, nj):
        oMi[:, i] = _compose(oMi[:, parents[i]], liMi[:, i])
    placed = _placements(rng, (4, n))  # transform by transform
    joint_at = _i64([-1, -1, 0, 1, -1, 2, 3])
    subspace = np.array([np.zeros(6), *SUBSPACES.values(), SUBSPACES["about z"], np.zeros(6)])
    subspace[6] = SUBSPACES["about -y"]
    turn_of = _i64([-1, -1, 0, 3, 1, 2, -1])  # every kind of motion turns
    turns = rng.normal(size=(n, 4)) * 0.1
    frame_joints = _i64([0, 3, 5, 6])
    frame_placements = _placements(rng, (4,))
    frame_at = _i64([-1, 1, -1, 3])
    return (
        liMi,
        oMi,
        placed,
        parents,
        joint_at,
        turn_of,
        turns,
        subspace,
        frame_joints,
        frame_placements,
        frame_at,
    )


def _chain_sums(case):
    (liMi, oMi, placed, parents, joint_at, turn_of, turns, subspace, fj, fp, fa) = case
    n, nj = liMi.shape[:2]
    oD = np.empty_like(liMi)
    oD[:, 0] = np.eye(4)
    for i in range(1, nj):
        if joint_at[i] < 0:
            oD[:, i] = _compose(oD[:, parents[i]], liMi[:, i])
        else:
            oD[:, i] = _compose(_compose(oD[:, parents[i]], placed[joint_at[i]]), liMi[:, i])
        if turns is not None and turn_of[i] >= 0:
            oD[:, i] = _turn(oD[:, i], subspace[i], turns[:, turn_of[i]])
    oMf_r = _compose(oMi[:, fj], fp)
    carried = oD[:, fj].copy()
    for f, at in enumerate(fa):
        if at >= 0:
            carried[:, f] = _compose(oD[:, fj[f]], placed[at])
    return oD, oMf_r, _compose(carried, fp)


def _run_chain(case, turns=None):
    liMi = case[0]
    n, nj = liMi.shape[:2]
    nf = case[8].size
    outs = np.empty((n, nj, 4, 4)), np.empty((n, nf, 4, 4)), np.empty((n, nf, 4, 4))
    args = list(case)
    if turns is not None:
        args[6] = turns
    _chain.chain(*args, *outs)
    return outs


def test_chain_is_its_documented_sums_bit_for_bit():
    """oD[i] = oD[parent] section liMi[i] turn_i, oMi where unbent, and the frames, to the bit."""
    case = _tree(np.random.default_rng(45), 8)
    for got, want in zip(_run_chain(case), _chain_sums(case), strict=True):
        _same(got, want)


def test_chain_takes_the_turns_as_columns_or_arrays_or_none():
    """The turns as an (n, g) array, as g (n,) views, or none at all: the same bits."""
    case = _tree(np.random.default_rng(46), 5)
    columns = _run_chain(case)
    views = _run_chain(case, [case[6][:, c] for c in range(case[6].shape[1])])
    for a, b in zip(columns, views, strict=True):
        _same(a, b)
    unturned = list(case)
    unturned[6] = None
    for got, want in zip(_run_chain(tuple(unturned)), _chain_sums(tuple(unturned)), strict=True):
        _same(got, want)


def test_chain_of_one_pose_is_the_batchs():
    """A pose composed alone gives the batch's chain and frames bit for bit."""
    case = _tree(np.random.default_rng(47), 6)
    batch = _run_chain(case)
    for p in range(6):
        alone = tuple(
            a[p : p + 1] if k in (0, 1, 6) else a[:, p : p + 1] if k == 2 else a
            for k, a in enumerate(case)
        )
        for got, want in zip(_run_chain(alone), batch, strict=True):
            _same(got[0], want[p])


def test_bent_is_its_sums_and_the_relative_placement():
    """Riding joints: section liMi; turning ones: oD[parent]⁻¹ oD[i], to the bit and 1e-14."""
    rng = np.random.default_rng(48)
    case = _tree(rng, 6)
    liMi, parents = case[0], case[3]
    oD = _run_chain(case)[0]
    transforms = [rng.normal(size=(6, 4, 4)) for _ in range(2)]
    for t in transforms:
        t[:, 3] = [0.0, 0.0, 0.0, 1.0]
    riding = _i64([-1, -1, 1, 0, -1, -1, 1])
    giving = _i64([0, 0, 1, 0, 1, 1, 0])
    got = np.empty_like(liMi)
    _chain.bent(liMi, oD, parents, riding, giving, transforms, got)
    want = liMi.copy()
    for i in range(1, liMi.shape[1]):
        if riding[i] >= 0:
            want[:, i] = _compose(transforms[riding[i]], liMi[:, i])
        if giving[i]:
            Rp, Ri = oD[:, parents[i], :3, :3], oD[:, i, :3, :3]
            d = oD[:, i, :3, 3] - oD[:, parents[i], :3, 3]
            for r in range(3):  # R_pᵀ R_i and R_pᵀ d, summed over the rows k = 0, 1, 2
                for c in range(3):
                    want[:, i, r, c] = (Rp[:, 0, r] * Ri[:, 0, c] + Rp[:, 1, r] * Ri[:, 1, c]) + Rp[
                        :, 2, r
                    ] * Ri[:, 2, c]
                want[:, i, r, 3] = (Rp[:, 0, r] * d[:, 0] + Rp[:, 1, r] * d[:, 1]) + Rp[
                    :, 2, r
                ] * d[:, 2]
            np.testing.assert_allclose(
                got[:, i], np.linalg.inv(oD[:, parents[i]]) @ oD[:, i], atol=1e-13
            )
    _same(got, want)


# -- the engine ----------------------------------------------------------------------------


@pytest.mark.parametrize("all_frames", [False, True])
def test_engine_compose_of_one_pose_is_the_batchs_with_drives(all_frames):
    """The 52 m boom (a cylinder, four compliant joints): a pose alone is the batch's chain."""
    boom = boomkit.load(ROOT / "urdf" / "boom_52m_5rz.urdf")
    engine = boom.engine(boomkit.Load(payload=300.0))
    rng = np.random.default_rng(49)
    lo, hi = np.maximum(boom.lower, -np.pi), np.minimum(boom.upper, np.pi)
    q = lo + (hi - lo) * rng.uniform(0.1, 0.9, (5, lo.size))
    batch = engine.evaluate(q, all_frames=all_frames)
    for p in range(5):
        one = engine.evaluate(q[p : p + 1], all_frames=all_frames)
        _same(one.oMi_deflected[0], batch.oMi_deflected[p])
        _same(one.endpoint_deflected[0], batch.endpoint_deflected[p])
        _same(one.rotation_deflected[0], batch.rotation_deflected[p])
        if all_frames:
            _same(one.oMf_deflected[0], batch.oMf_deflected[p])


# -- bad input -----------------------------------------------------------------------------


def test_bad_input_is_a_clear_error():
    """Wrong types, shapes, dtypes and indices raise TypeError or ValueError, never crash."""
    rng = np.random.default_rng(50)
    responses, link, site, jRb, axis = _section_case(rng, 3)
    out = np.empty((link.size, 3, 4, 4))
    with pytest.raises(TypeError):
        _chain.sections(responses, link, site, jRb, axis)  # too few
    with pytest.raises(TypeError):
        _chain.sections(object(), link, site, jRb, axis, out)
    with pytest.raises(TypeError):
        _chain.sections(responses, link.astype(float), site, jRb, axis, out)
    with pytest.raises(TypeError):
        bad = [(x.astype(np.float32), d, r) for x, d, r in responses]
        _chain.sections(bad, link, site, jRb, axis, out)
    with pytest.raises(ValueError):
        _chain.sections(responses, link, site + 5, jRb, axis, out)
    with pytest.raises(ValueError):
        _chain.sections(responses, link + 2, site, jRb, axis, out)
    with pytest.raises(ValueError):
        _chain.sections(responses, link, site, jRb[:2], axis, out)
    with pytest.raises(ValueError):
        _chain.sections([(x, d[:, :1], r) for x, d, r in responses], link, site, jRb, axis, out)
    with pytest.raises(TypeError):
        frozen = out.copy()
        frozen.flags.writeable = False
        _chain.sections(responses, link, site, jRb, axis, frozen)
    case = _tree(rng, 3)
    with pytest.raises(TypeError):
        _chain.chain(*case)
    bad = list(case)
    bad[3] = _i64([0, 0, 5, 2, 2, 4, 1])  # a parent after its child
    with pytest.raises(ValueError):
        _run_chain(tuple(bad))
    bad = list(case)
    bad[1] = case[1][:, :3]
    with pytest.raises(ValueError):
        _run_chain(tuple(bad))
    bad = list(case)
    bad[6] = case[6][:, :1]  # fewer turns than turn_of names
    with pytest.raises(ValueError):
        _run_chain(tuple(bad))
    bad = list(case)
    bad[6] = "turns"
    with pytest.raises(TypeError):
        _run_chain(tuple(bad))
    with pytest.raises(TypeError):
        _chain.bent(case[0], case[0], case[3], case[4], case[5], None, np.empty_like(case[0]))
    with pytest.raises(ValueError):
        _chain.jacobian(
            np.zeros((3, 3)),
            case[0],
            _i64([9]),
            _i64([0]),
            _i64([1]),
            np.zeros((1, 3)),
            np.empty((3, 6, 2)),
        )
    with pytest.raises(ValueError):
        _chain.jacobian(
            np.zeros((3, 2)),
            case[0],
            _i64([1]),
            _i64([0]),
            _i64([1]),
            np.zeros((1, 3)),
            np.empty((3, 6, 2)),
        )
    with pytest.raises(ValueError):
        _chain.turn_joint(np.empty((2, 4, 4)), np.zeros(6), np.zeros(3))


def test_joints_nothing_bends_above_keep_their_rigid_placements_bit_for_bit():
    """The 24 m boom's slew and first luffing joints: oD is the vector backend's oMi."""
    boom = boomkit.load(ROOT / "urdf" / "boom_24m_3r.urdf")
    engine = boom.engine(boomkit.Load(payload=200.0))
    unmoved = [
        i
        for i in range(1, engine.nj)
        if engine.parents[i] == 0 and i not in engine.joint_site and i not in engine.drive.giving
    ]
    assert unmoved
    rng = np.random.default_rng(51)
    lo, hi = np.maximum(boom.lower, -np.pi), np.minimum(boom.upper, np.pi)
    state = engine.evaluate(lo + (hi - lo) * rng.uniform(size=(9, lo.size)))
    _same(state.oMi_deflected[:, unmoved], state.oMi_rigid[:, unmoved])


def test_link_tips_are_their_sums_and_the_tips_of_the_pose():
    """One pose's links' tips: the products written out, and the placements' own arithmetic."""
    from conftest import ROOT

    import boomkit

    boom = boomkit.load(ROOT / "urdf" / "boom_52m_5rz.urdf")
    rng = np.random.default_rng(29)
    q = rng.uniform(np.maximum(boom.lower, -1.0), np.minimum(boom.upper, 1.0))
    state = boom.pose(q, load=boomkit.Load(line_mass=29.5))
    engine = boom.engine(boomkit.Load(line_mass=29.5))
    batch = engine.evaluate(q[None], all_frames=True)
    for k, (t, link) in enumerate(zip(engine.tables, state.links, strict=True)):
        j, jRb, axis = t.link.joint_id, t.link.jRb, t.link.axis
        r, r_d = batch.oMi_rigid[0, j], batch.oMi_deflected[0, j]
        d, rv, span = (
            batch.tip_displacement[0, k],
            batch.tip_rotation_vector[0, k],
            batch.spans[0, k],
        )

        def rot(m, v):
            return np.array([(m[i, 0] * v[0] + m[i, 1] * v[1]) + m[i, 2] * v[2] for i in range(3)])

        u, tip = rot(jRb, d), axis * span
        assert np.array_equal(link.tip_rigid, rot(r, tip) + r[:3, 3])
        assert np.array_equal(link.tip_deflected, rot(r_d, tip + u) + r_d[:3, 3])
        assert np.array_equal(link.elastic_tip_displacement, rot(r, u))
        assert np.array_equal(link.elastic_tip_rotation, rot(r, rot(jRb, rv)))
        # And what they are: the tip's point carried by the rigid and the bent chain.
        np.testing.assert_allclose(link.tip_rigid, r[:3, :3] @ tip + r[:3, 3], atol=1e-12)
    with pytest.raises(ValueError, match="joints: out of range"):
        z = np.zeros((1, 3))
        _chain.link_tips(
            np.zeros((2, 4, 4)), np.zeros((2, 4, 4)), np.array([5]), np.zeros((1, 3, 3)), z,
            np.zeros(1), z, z, *(np.empty((1, 3)) for _ in range(4)),
        )  # fmt: skip
