"""The second-order iteration's kernels (boomkit/_second_order.c) against what they document.

``bend`` and ``displaced`` are held to their sums written out in numpy elementwise, in the
kernels' order (bit for bit); the shortening to its closed form for polynomial slopes;
Anderson's mix to the least-squares problem it solves. One pose and a batch give the
same bits; bad input raises TypeError or ValueError.
"""

from __future__ import annotations

import numpy as np
import pytest
from checks import cross_sums

from boomkit import _second_order
from boomkit.beam import BeamStiffness
from boomkit.theories.beam_column import GAUSS_F, GAUSS_FIT, GAUSS_W, basis, kernel_map
from boomkit.theories.iterates import anderson

NODES = GAUSS_F.size
BLOCK = 8  # the kernel's poses per block (the sums do not depend on it)


def _beam(seed: int, n: int = 11, s: int = 13, k: int = 2, nr: int = 0):
    """Random node rotations, loads and first-order responses of n poses, s sections."""
    rng = np.random.default_rng(seed)
    S = s + 4  # the response read has more sections than the output (a view's strides)
    rot_d = rng.normal(size=(n, S, 3)) * 1e-2
    L = rng.uniform(5.0, 12.0, n)
    q_root, q_tip = rng.normal(size=(n, 3)) * 1e3, rng.normal(size=(n, 3)) * 1e3
    forces = rng.normal(size=(n, k + 1, 3)) * 1e4
    ramps = rng.normal(size=(n, nr, 3)) * 1e2
    base_disp, base_rot = rng.normal(size=(2, n, s, 3)) * 1e-3
    f = np.sort(rng.uniform(0.0, 1.0, s))
    f[0], f[-1] = 0.0, 1.0
    x = L[:, None] * f
    alpha = np.sort(rng.uniform(0.1, 1.0, k))
    return rot_d, L, q_root, q_tip, forces, ramps, base_disp, base_rot, x, f, alpha


def _bend_by_hand(rot_d, g0, L, q_root, q_tip, forces, loaded, ramps, maps, stiff, base_d, base_r):
    """The sums of ``bend`` written out elementwise, in its order (no shortening)."""
    n, s = base_d.shape[:2]
    cy = np.zeros((n, NODES))
    cz = np.zeros((n, NODES))
    for p in range(NODES):
        for j in range(NODES):
            cy[:, p] += GAUSS_FIT[p, j] * rot_d[:, g0 + j, 2]
            cz[:, p] += GAUSS_FIT[p, j] * -rot_d[:, g0 + j, 1]
    L2, L3 = L * L, L * L * L
    dq = q_tip - q_root
    terms = [L2[:, None] * (q_root + dq / 2.0), L2[:, None] * -q_root, L2[:, None] * (-dq / 2.0)]
    terms += [L[:, None] * forces[:, i] for i in range(loaded)]
    terms += [L3[:, None] * ramps[:, i] for i in range(ramps.shape[1])]
    m = len(terms)
    per_pose = maps.ndim == 4
    sums = []
    for comp in range(3):
        c = 0 if maps.shape[-3] == 1 else comp
        acc = np.zeros((n, 2 * s))
        for t in range(m):
            wx, wy, wz = terms[t][:, 0], terms[t][:, 1], terms[t][:, 2]
            for p in range(NODES):
                pair = (wz * cy[:, p] - wy * cz[:, p], wx * cz[:, p], wx * cy[:, p])[comp]
                row = (
                    maps[:, c, t * 2 * s : (t + 1) * 2 * s, p]
                    if per_pose
                    else maps[c, t * 2 * s : (t + 1) * 2 * s, p]
                )
                acc = acc + row * pair[:, None]
        sums.append(-acc if comp == 2 else acc)
    tw, by, bz = sums
    disp, rot = np.zeros((n, s, 3)), np.zeros((n, s, 3))
    Lc, L2c = L[:, None], L2[:, None]
    if np.isfinite(stiff[0]):
        rot[..., 0] = Lc * tw[:, :s] / stiff[0]
    if np.isfinite(stiff[1]):
        rot[..., 1] = Lc * by[:, :s] / stiff[1]
        disp[..., 2] = -(L2c * by[:, s:] / stiff[1])
    if np.isfinite(stiff[2]):
        rot[..., 2] = Lc * bz[:, :s] / stiff[2]
        disp[..., 1] = L2c * bz[:, s:] / stiff[2]
    return disp + base_d, rot + base_r


def _call_bend(
    rot_d,
    g0,
    L,
    q_root,
    q_tip,
    forces,
    loaded,
    ramps,
    maps,
    stiff,
    base_d,
    base_r,
    x,
    wanted=None,
    values=None,
    weights=None,
):
    n, s = base_d.shape[:2]
    disp, rot = np.empty((n, s, 3)), np.empty((n, s, 3))
    none = np.zeros(0)
    _second_order.bend(
        rot_d, g0, L, q_root, q_tip, forces, loaded, ramps, maps, stiff, GAUSS_FIT,
        base_d, base_r, x,
        np.zeros(0, dtype=np.int64) if wanted is None else wanted,
        none if values is None else values, none if weights is None else weights, disp, rot,
    )  # fmt: skip
    return disp, rot


@pytest.mark.parametrize("per_pose", [False, True])
@pytest.mark.parametrize("GJ", [2e6, np.inf])
def test_bend_is_its_sums_written_out(per_pose, GJ):
    """The beam-column response plus first order's: the documented sums, bit for bit."""
    rot_d, L, q0, q1, forces, ramps, bd, br, x, f, alpha = _beam(3)
    stiffness = BeamStiffness(EI=3e6, EI_lateral=5e6, GJ=GJ)
    n = L.size
    where = basis(np.tile(f, (n, 1)), np.tile(alpha, (n, 1))) if per_pose else basis(f, alpha)
    maps, stiff = kernel_map(stiffness, where)
    args = (rot_d, 2, L, q0, q1, forces, alpha.size, ramps, maps, stiff, bd, br)
    got = _call_bend(*args, x)
    want = _bend_by_hand(*args)
    np.testing.assert_array_equal(got[0], want[0])
    np.testing.assert_array_equal(got[1], want[1])


def test_bend_with_three_maps_and_ramps_is_its_sums_written_out():
    """A tapered link's three maps (compliance inside, stiffnesses one), ramps among the terms."""
    rot_d, L, q0, q1, forces, ramps, bd, br, x, f, alpha = _beam(4, nr=2)
    rng = np.random.default_rng(40)
    m = 3 + alpha.size + 2
    maps = rng.normal(size=(3, m * 2 * f.size, NODES)) * 1e-7
    args = (rot_d, 1, L, q0, q1, forces, alpha.size, ramps, maps, np.ones(3), bd, br)
    got = _call_bend(*args, x)
    want = _bend_by_hand(*args)
    np.testing.assert_array_equal(got[0], want[0])
    np.testing.assert_array_equal(got[1], want[1])


@pytest.mark.parametrize("per_pose", [False, True])
def test_bend_of_one_pose_is_its_row_of_the_batch(per_pose):
    """Poses sum in blocks sharing a map: alone, each gives its batch row's bits."""
    n = 2 * BLOCK + 3
    rot_d, L, q0, q1, forces, ramps, bd, br, x, f, alpha = _beam(5, n=n)
    stiffness = BeamStiffness(EI=3e6, EI_lateral=5e6, GJ=2e6)
    where = basis(np.tile(f, (n, 1)), np.tile(alpha, (n, 1))) if per_pose else basis(f, alpha)
    maps, stiff = kernel_map(stiffness, where)
    wanted = np.array([0, 3, f.size - 1], dtype=np.int64)
    batch = _call_bend(rot_d, 2, L, q0, q1, forces, 2, ramps, maps, stiff, bd, br, x, wanted)
    for i in (0, BLOCK - 1, BLOCK, n - 1):
        one = _call_bend(
            rot_d[i : i + 1], 2, L[i : i + 1], q0[i : i + 1], q1[i : i + 1], forces[i : i + 1],
            2, ramps[i : i + 1], maps[i : i + 1] if per_pose else maps, stiff,
            bd[i : i + 1], br[i : i + 1], x[i : i + 1], wanted,
        )  # fmt: skip
        np.testing.assert_array_equal(one[0], batch[0][i : i + 1])
        np.testing.assert_array_equal(one[1], batch[1][i : i + 1])


@pytest.mark.parametrize("n", range(1, BLOCK + 2))
def test_bend_of_a_short_batch_is_its_poses_alone(n):
    """A block of fewer poses sums in fewer lanes (2, 4 or 8): each pose's bits the same."""
    rot_d, L, q0, q1, forces, ramps, bd, br, x, f, alpha = _beam(6, n=n)
    maps, stiff = kernel_map(BeamStiffness(EI=3e6, EI_lateral=5e6, GJ=2e6), basis(f, alpha))
    args = (rot_d, 2, L, q0, q1, forces, 2, ramps, maps, stiff, bd, br)
    batch = _call_bend(*args, x)
    np.testing.assert_array_equal(batch[0], _bend_by_hand(*args)[0])
    for i in range(n):
        one = _call_bend(
            rot_d[i : i + 1], 2, L[i : i + 1], q0[i : i + 1], q1[i : i + 1], forces[i : i + 1],
            2, ramps[i : i + 1], maps, stiff, bd[i : i + 1], br[i : i + 1], x[i : i + 1],
        )  # fmt: skip
        np.testing.assert_array_equal(one[0], batch[0][i : i + 1])
        np.testing.assert_array_equal(one[1], batch[1][i : i + 1])


def test_nodes_are_the_loads_then_the_nodes():
    """The point loads, then zero forces and the couples (zero when None) at L f_j."""
    rng = np.random.default_rng(9)
    n, k = 3, 4
    block = rng.normal(size=(n, 7 * k + 5))  # fields read as views, with strides
    forces = block[:, : 3 * k].reshape(n, k, 3)
    moments = block[:, 3 * k : 6 * k].reshape(n, k, 3)
    positions, L = block[:, 6 * k : 7 * k], block[:, -1]
    couples = rng.normal(size=(n, NODES, 3))
    for given in (None, couples):
        out = np.empty((n, k + NODES, 3)), np.empty((n, k + NODES, 3)), np.empty((n, k + NODES))
        _second_order.nodes(forces, moments, given, positions, L, GAUSS_F, *out)
        zero = np.zeros((n, NODES, 3))
        np.testing.assert_array_equal(out[0], np.concatenate([forces, zero], axis=1))
        want = np.concatenate([moments, zero if given is None else given], axis=1)
        np.testing.assert_array_equal(out[1], want)
        np.testing.assert_array_equal(
            out[2], np.concatenate([positions, L[:, None] * GAUSS_F], axis=1)
        )
    with pytest.raises(TypeError):
        _second_order.nodes(forces.astype(np.float32), moments, None, positions, L, GAUSS_F, *out)
    with pytest.raises(ValueError):
        _second_order.nodes(forces, moments[:, :-1], None, positions, L, GAUSS_F, *out)
    with pytest.raises(ValueError):
        short = np.empty((n, k + NODES - 1, 3))
        _second_order.nodes(forces, moments, None, positions, L, GAUSS_F, short, *out[1:])
    with pytest.raises(TypeError):
        _second_order.nodes(forces, moments, None, positions, L)


@pytest.mark.parametrize("second", [False, True])
def test_judge_is_the_iterations_judgement_in_numpy(second):
    """The moves, ratios, contraction, converged and grown poses: numpy's, bit for bit."""
    rng = np.random.default_rng(11)
    n, D, F, frame = 9, 20, 3, 1
    x = rng.normal(size=(n, D))
    mapped = x + rng.normal(size=(n, D)) * np.logspace(-12, -2, n)[:, None]
    tips = np.array([2, 3, 4, 17, 18, 19], dtype=np.int64)
    frames = rng.normal(size=(n, F, 4, 4))
    mframes = frames + rng.normal(size=(n, F, 4, 4)) * np.logspace(-12, -2, n)[:, None, None, None]
    mapped[4, 3] = np.nan  # a NaN move: not finite, never done
    residual = mapped - x
    norm = np.sqrt((residual * residual).sum(axis=1))
    last_norm = norm * rng.uniform(0.5, 1.5, n)
    last_norm[0], last_norm[1] = np.inf, 0.0  # the first step; a residual of zero
    left, growing = rng.uniform(0.1, 3.0, n), rng.integers(0, 3, n).astype(np.int64)
    growing_in, left_in = growing.copy(), left.copy()
    out = np.empty(n), np.empty(n), np.empty(n, dtype=bool), np.empty(n, dtype=bool)
    got = _second_order.judge(
        mapped, x, tips, mframes, frames, frame, norm, last_norm, second, left, growing,
        *out, 1e-7, 0.1,
    )  # fmt: skip
    change, ratio, done, grew = out
    watch = np.concatenate([x[:, tips], frames[:, frame, :3, 3]], axis=1)
    moved = np.concatenate([mapped[:, tips], mframes[:, frame, :3, 3]], axis=1)
    want_change = np.abs(moved - watch).max(axis=1)
    np.testing.assert_array_equal(change, want_change)
    with np.errstate(divide="ignore", invalid="ignore"):
        want_ratio = np.where(np.isfinite(last_norm), norm / last_norm, 0.0)
    np.testing.assert_array_equal(ratio, want_ratio)
    want_left = left_in
    if second:
        rho = np.clip(np.nan_to_num(want_ratio), 0.0, 0.999)
        want_left = np.maximum(0.1, rho / (1.0 - rho))
    np.testing.assert_array_equal(left, want_left)
    want_done = want_change * want_left < 1e-7
    np.testing.assert_array_equal(done, want_done)
    # A NaN move: not finite, growth left as it was.
    assert got == (int(want_done.sum()), False, False)
    np.testing.assert_array_equal(growing, growing_in)
    mapped[4, 3] = x[4, 3]
    got = _second_order.judge(
        mapped, x, tips, mframes, frames, frame, norm, last_norm, second, left, growing,
        *out, 1e-7, 0.1,
    )  # fmt: skip
    np.testing.assert_array_equal(grew, norm > last_norm)
    want_growing = np.where(norm > last_norm, growing_in + 1, 0)
    np.testing.assert_array_equal(growing, want_growing)
    assert got[1:] == (True, bool(np.any(want_growing[~done] >= 3)))
    with pytest.raises(ValueError):
        _second_order.judge(
            mapped, x, tips + D, mframes, frames, frame, norm, last_norm, second, left,
            growing, *out, 1e-7, 0.1,
        )  # fmt: skip
    with pytest.raises(TypeError):
        _second_order.judge(
            mapped, x, tips, mframes, frames, frame, norm, last_norm, second, left,
            growing.astype(float), *out, 1e-7, 0.1,
        )  # fmt: skip


@pytest.mark.parametrize("step", [1, 2])
def test_probe_step_is_the_disturbances_step_in_numpy(step):
    """The mapped disturbance, its size, growth and which go on: numpy's, bit for bit."""
    rng = np.random.default_rng(12)
    n, D, near = 7, 15, 0.5
    rows = np.array([0, 2, 3, 5, 6], dtype=np.int64)
    mapped = rng.normal(size=(n, D))
    disturbed = mapped[rows] + rng.normal(size=(rows.size, D)) * 1e-4
    disturbed[3, 4] = np.nan  # a NaN move
    tips = np.array([1, 4, 9, 14], dtype=np.int64)
    first = rng.uniform(0.0, 2e-4, rows.size)
    first[1] = 0.0  # no first move: its growth is not finite
    done = rng.uniform(size=n) < 0.4
    delta, size, growth = np.empty((rows.size, D)), np.empty(rows.size), np.empty(rows.size)
    going = np.empty(rows.size, dtype=bool)
    got = _second_order.probe_step(
        disturbed, mapped, rows, tips, first, done, step, near, delta, size, growth, going
    )
    want_delta = disturbed - mapped[rows]
    want_size = np.abs(want_delta[:, tips]).max(axis=1)
    np.testing.assert_array_equal(size, want_size)
    if step == 1:
        want_growth = np.full(rows.size, np.nan)
        want_going = ~done[rows]
    else:
        with np.errstate(divide="ignore", invalid="ignore"):
            ratio, scale = want_size / first, first / want_size
        want_growth = np.where(np.isfinite(ratio), ratio, np.inf)
        want_going = ~done[rows] & (want_growth >= near)
        want_delta = want_delta * scale[:, None]
    np.testing.assert_array_equal(delta, want_delta)
    np.testing.assert_array_equal(growth, want_growth)
    np.testing.assert_array_equal(going, want_going)
    assert got == int(want_going.sum())
    with pytest.raises(ValueError):
        _second_order.probe_step(
            disturbed, mapped, rows + n, tips, first, done, step, near, delta, size, growth,
            going,
        )  # fmt: skip
    with pytest.raises(TypeError):
        _second_order.probe_step(
            disturbed, mapped, rows, tips, first, done.astype(float), step, near, delta, size,
            growth, going,
        )  # fmt: skip


def _polynomial_slopes(seed: int, n: int):
    """Node rotations of polynomial slopes, and the closed form of their shortening.

    v' = a1 t + a2 t², w' = b1 t + b3 t³ (t the span fraction): ½ L ∫₀ᶠ (v'² + w'²) dt.
    """
    rng = np.random.default_rng(seed)
    a1, a2, b1, b3 = rng.normal(size=(4, n, 1)) * 1e-2
    t = GAUSS_F[None]
    rot = np.zeros((n, NODES + 3, 3))
    rot[:, 1 : 1 + NODES, 2] = a1 * t + a2 * t**2  # v' = rot_z
    rot[:, 1 : 1 + NODES, 1] = -(b1 * t + b3 * t**3)  # w' = -rot_y

    def closed(f, L):
        v2 = a1**2 * f**3 / 3 + a1 * a2 * f**4 / 2 + a2**2 * f**5 / 5
        w2 = b1**2 * f**3 / 3 + 2 * b1 * b3 * f**5 / 5 + b3**2 * f**7 / 7
        return 0.5 * L[:, None] * (v2 + w2)

    return rot, closed


@pytest.mark.parametrize("fixed", [True, False])
def test_shortening_is_the_closed_form_of_polynomial_slopes(fixed):
    """½ L ∫₀ᶠ (v′² + w′²): the fixed route's quadrature and the moving route's closed form."""
    n = 5
    rot, closed = _polynomial_slopes(6, n)
    L = np.linspace(6.0, 10.0, n)
    f = np.array([0.0, 0.25, 0.5, 0.8, 0.9, 1.0, 0.6, 0.3, 0.1, 0.7, 1.0])
    x = L[:, None] * f
    wanted = np.array([1, 3, 4, 10], dtype=np.int64)
    values = weights = np.zeros(0)
    if fixed:
        fw = f[wanted]
        mapped = (fw[:, None] * GAUSS_F).reshape(-1)
        values = np.ascontiguousarray((np.vander(mapped, NODES, increasing=True) @ GAUSS_FIT).T)
        weights = (fw[:, None] * GAUSS_W).reshape(-1)
    out = np.full(x.shape, 7.0)
    _second_order.shortening(rot, 1, L, x, GAUSS_FIT, wanted, values, weights, out)
    # Exact for these slopes up to the rounding of GAUSS_FIT (an inverse Vandermonde
    # matrix of condition ~1e4): 1e-11 relative.
    np.testing.assert_allclose(out[:, wanted], closed(f[wanted][None], L), rtol=1e-11, atol=0)
    rest = np.setdiff1d(np.arange(f.size), wanted)
    assert np.all(out[:, rest] == 7.0)  # the others left as they are
    # bend subtracts the same numbers from the x displacement of its response.
    zero = np.zeros((n, f.size, 3))
    maps, stiff = kernel_map(
        BeamStiffness(EI=np.inf, EI_lateral=np.inf, GJ=np.inf), basis(f, np.zeros(0))
    )
    disp, got_rot = _call_bend(
        rot, 1, L, np.zeros((n, 3)), np.zeros((n, 3)), np.zeros((n, 0, 3)), 0,
        np.zeros((n, 0, 3)), maps, stiff, zero, rot, x, wanted, values, weights,
    )  # fmt: skip
    np.testing.assert_array_equal(got_rot, rot)
    np.testing.assert_array_equal(disp[:, wanted, 0], -out[:, wanted])
    # One pose alone: its row's bits.
    one = np.zeros((1, f.size))
    _second_order.shortening(rot[2:3], 1, L[2:3], x[2:3], GAUSS_FIT, wanted, values, weights, one)
    np.testing.assert_array_equal(one[0, wanted], out[2, wanted])


_cross = cross_sums  # cross3 of _kernels.h


def test_displaced_is_its_sums_written_out():
    """The moment jRb (Σⱼ Wⱼ L u(xⱼ) × q(xⱼ) + Σₐ uₐ × Fₐ) into extra[:, joint, 3:], bit for bit."""
    rng = np.random.default_rng(8)
    n, g0, npt, first = 9, 2, 3, 1
    disp = rng.normal(size=(n, g0 + NODES + npt + 2, 3)) * 1e-2
    L = rng.uniform(5.0, 12.0, n)
    q0, q1 = rng.normal(size=(2, n, 3)) * 1e3
    ramps = rng.normal(size=(n, 2, 3)) * 1e2
    rpos = L[:, None] * np.array([0.3, 0.6])
    forces = rng.normal(size=(n, first + npt + 1, 3)) * 1e4
    jRb = np.linalg.qr(rng.normal(size=(3, 3)))[0].copy()
    extra = np.zeros((n, 4, 6))
    _second_order.displaced(
        disp, g0, L, q0, q1, ramps, rpos, forces, first, npt, GAUSS_F, GAUSS_W, jRb, 2, extra
    )
    moment = np.zeros((n, 3))
    for j in range(NODES):
        x = L * GAUSS_F[j]
        f = x / L
        q = q0 + (q1 - q0) * f[:, None]
        for r in range(2):
            q = q + np.maximum(x - rpos[:, r], 0.0)[:, None] * ramps[:, r]
        moment = moment + (GAUSS_W[j] * L)[:, None] * _cross(disp[:, g0 + j], q)
    for a in range(npt):
        moment = moment + _cross(disp[:, g0 + NODES + a], forces[:, first + a])
    want = (jRb[:, 0] * moment[:, None, 0] + jRb[:, 1] * moment[:, None, 1]) + jRb[:, 2] * moment[
        :, None, 2
    ]
    np.testing.assert_array_equal(extra[:, 2, 3:], want)
    assert np.all(extra[:, [0, 1, 3]] == 0.0) and np.all(extra[:, 2, :3] == 0.0)
    one = np.zeros((1, 4, 6))
    _second_order.displaced(
        disp[4:5], g0, L[4:5], q0[4:5], q1[4:5], ramps[4:5], rpos[4:5], forces[4:5],
        first, npt, GAUSS_F, GAUSS_W, jRb, 2, one,
    )  # fmt: skip
    np.testing.assert_array_equal(one[0], extra[4])
    # The loads read at given rows (of five poses' loads): those rows' loads, in place.
    rows = np.array([4, 4, 0, 3, 2, 2, 1, 0, 3], dtype=np.int64)
    read, gathered = np.zeros((n, 4, 6)), np.zeros((n, 4, 6))
    _second_order.displaced(
        disp, g0, L, q0[:5], q1[:5], ramps[:5], rpos[:5], forces[:5], first, npt, GAUSS_F,
        GAUSS_W, jRb, 2, read, rows,
    )  # fmt: skip
    _second_order.displaced(
        disp, g0, L, q0[rows], q1[rows], ramps[rows], rpos[rows], forces[rows], first, npt,
        GAUSS_F, GAUSS_W, jRb, 2, gathered,
    )  # fmt: skip
    np.testing.assert_array_equal(read, gathered)
    with pytest.raises(ValueError):  # the loads' rows disagree (forces have 9)
        _second_order.displaced(
            disp, g0, L, q0[:5], q1[:5], ramps[:5], rpos[:5], forces, first, npt, GAUSS_F,
            GAUSS_W, jRb, 2, read, rows,
        )  # fmt: skip
    with pytest.raises(ValueError):  # a row beyond the loads
        _second_order.displaced(
            disp, g0, L, q0, q1, ramps, rpos, forces, first, npt, GAUSS_F, GAUSS_W, jRb, 2,
            read, rows + n,
        )  # fmt: skip


def test_anderson_is_the_regularised_least_squares_mix():
    """The mix G − ΔG γ, γ of the normal equations regularised by 1e-10 of the trace."""
    rng = np.random.default_rng(9)
    n, m, D = 6, 3, 40
    G, F = rng.normal(size=(2, n, D))
    dG, dF = rng.normal(size=(2, n, m, D))
    dF[1, 2] = 0.0  # an empty column: γ 0 there
    dG[1, 2] = 0.0
    history = np.array([3, 2, 0, 1, 3, 3])
    got = anderson(G, F, dG, dF, history)
    for i in range(n):
        if history[i] == 0:
            np.testing.assert_array_equal(got[i], G[i])  # a plain step
            continue
        gram = dF[i] @ dF[i].T
        gram = gram + (1e-10 * np.trace(gram) + 1e-300) * np.eye(m)
        gamma = np.linalg.solve(gram, dF[i] @ F[i])
        np.testing.assert_allclose(got[i], G[i] - gamma @ dG[i], rtol=1e-12, atol=1e-12)
        # γ minimises |F − ΔFᵀ γ| (the regularisation moves it by far less than this).
        lstsq = np.linalg.lstsq(dF[i].T[:, : 2 if i == 1 else m], F[i], rcond=None)[0]
        np.testing.assert_allclose(gamma[: lstsq.size], lstsq, rtol=1e-7, atol=1e-12)
    one = anderson(G[3:4], F[3:4], dG[3:4], dF[3:4], history[3:4])
    np.testing.assert_array_equal(one[0], got[3])


def test_bad_input_raises_type_or_value_errors():
    rot_d, L, q0, q1, forces, ramps, bd, br, x, f, alpha = _beam(10, n=3)
    stiffness = BeamStiffness(EI=3e6, EI_lateral=5e6, GJ=2e6)
    maps, stiff = kernel_map(stiffness, basis(f, alpha))
    args = [rot_d, 2, L, q0, q1, forces, 2, ramps, maps, stiff, bd, br, x]
    _call_bend(*args)  # the good call
    with pytest.raises(TypeError):
        _call_bend(rot_d.astype(np.float32), *args[1:])
    with pytest.raises(TypeError):
        _call_bend(rot_d, "2", *args[2:])
    with pytest.raises(ValueError):
        _call_bend(rot_d, -1, *args[2:])
    with pytest.raises(ValueError):
        _call_bend(rot_d, rot_d.shape[1], *args[2:])  # the nodes beyond the sections
    with pytest.raises(ValueError):
        _call_bend(*args[:6], 3, *args[7:])  # a map of other terms
    with pytest.raises(ValueError):
        _call_bend(*args[:2], L[:2], *args[3:])
    with pytest.raises(ValueError):
        _call_bend(*args[:8], maps[:, :-1], *args[9:])
    with pytest.raises(ValueError):
        _call_bend(*args, np.array([0, 99]))  # wanted out of range
    with pytest.raises(ValueError):  # the shortening's nodes beyond the output's sections
        _call_bend(rot_d, f.size - 4, *args[2:], np.array([0]))
    with pytest.raises(TypeError):
        _second_order.bend(*args[:5])
    extra = np.zeros((3, 2, 6))
    good = [
        bd,
        2,
        L,
        q0,
        q1,
        ramps,
        np.zeros((3, 0)),
        forces,
        0,
        1,
        GAUSS_F,
        GAUSS_W,
        np.eye(3),
        1,
        extra,
    ]
    _second_order.displaced(*good)
    with pytest.raises(ValueError):
        _second_order.displaced(*good[:13], 2, extra)  # joint out of range
    with pytest.raises(ValueError):
        _second_order.displaced(*good[:9], 99, *good[10:])  # more points than sections
    with pytest.raises(TypeError):
        _second_order.displaced(*good[:14], extra.astype(np.float32))
    with pytest.raises(ValueError):
        _second_order.displaced(*good[:10], GAUSS_F[:5], *good[11:])
    G = np.zeros((2, 4))
    out = np.empty((2, 4))
    _second_order.anderson(
        G, G, np.zeros((2, 3, 4)), np.zeros((2, 3, 4)), np.ones(2, dtype=np.int64), out
    )
    with pytest.raises(ValueError):
        _second_order.anderson(
            G, G, np.zeros((2, 3, 5)), np.zeros((2, 3, 5)), np.ones(2, dtype=np.int64), out
        )
    with pytest.raises(TypeError):
        _second_order.anderson(G, G, np.zeros((2, 3, 4)), np.zeros((2, 3, 4)), np.ones(2), out)
    with pytest.raises(TypeError):
        _second_order.anderson(
            G, G, np.zeros((2, 3, 4)), np.zeros((2, 3, 4)), np.ones(2, dtype=np.int64), G.T
        )
    sh = np.zeros((3, f.size))
    rot3 = np.zeros((3, f.size, 3))
    _second_order.shortening(rot3, 0, L, x, GAUSS_FIT, np.array([1]), np.zeros(0), np.zeros(0), sh)
    with pytest.raises(ValueError):
        _second_order.shortening(
            rot3, 0, L, x, GAUSS_FIT, np.array([1]), np.zeros(5), np.zeros(0), sh
        )
    with pytest.raises(ValueError):
        _second_order.shortening(
            rot3[:, :5], 0, L, x, GAUSS_FIT, np.array([1]), np.zeros(0), np.zeros(0), sh
        )
    with pytest.raises(TypeError):
        _second_order.shortening(
            rot3, 0, L, x, GAUSS_FIT, np.array([1.0]), np.zeros(0), np.zeros(0), sh
        )


def test_couples_are_their_sums_written_out():
    """W L u′ × V at the nodes into the last 8 moments: bit for bit, and V is outboard's."""
    from boomkit.statics import LinkLoads, outboard

    rng = np.random.default_rng(12)
    n, g0, K = 7, 3, 4 + NODES
    rot = rng.normal(size=(n, g0 + NODES + 2, 3)) * 1e-2
    L = rng.uniform(5.0, 12.0, n)
    q0, q1 = rng.normal(size=(2, n, 3)) * 1e3
    ramps = rng.normal(size=(n, 2, 3)) * 1e2
    rpos = L[:, None] * np.array([0.3, 0.6])
    forces = rng.normal(size=(n, K, 3)) * 1e4
    positions = L[:, None] * np.concatenate([rng.uniform(0.0, 1.0, K - NODES), GAUSS_F])
    moments = rng.normal(size=(n, K, 3))
    before = moments.copy()
    _second_order.couples(
        rot, g0, L, L, q0, q1, ramps, rpos, forces, positions, GAUSS_F, GAUSS_W, moments
    )
    np.testing.assert_array_equal(moments[:, :-NODES], before[:, :-NODES])
    loads = LinkLoads.trusted(
        length=L, q_root=q0, q_tip=q1, forces=forces, moments=moments, positions=positions,
        ramps=ramps, ramp_positions=rpos,
    )  # fmt: skip
    V_ref = outboard(loads, L[:, None] * GAUSS_F)
    for j in range(NODES):
        x = L * GAUSS_F[j]
        dq = q1 - q0
        V = q0 * (L - x)[:, None] + dq * (L * L - x * x)[:, None] / (2.0 * L)[:, None]
        for r in range(2):
            inner = np.maximum(x - rpos[:, r], 0.0)
            V = V + (((L - rpos[:, r]) ** 2 - inner * inner) / 2.0)[:, None] * ramps[:, r]
        for a in range(K):
            V = V + np.where((positions[:, a] > x)[:, None], forces[:, a], 0.0)
        np.testing.assert_allclose(V, V_ref[:, j], rtol=1e-13, atol=1e-9)
        slope = np.stack([np.zeros(n), rot[:, g0 + j, 2], -rot[:, g0 + j, 1]], axis=1)
        want = (GAUSS_W[j] * L)[:, None] * _cross(slope, V)
        np.testing.assert_array_equal(moments[:, K - NODES + j], want)
    with pytest.raises(ValueError):
        _second_order.couples(
            rot, g0, L, L, q0, q1, ramps, rpos, forces, positions, GAUSS_F, GAUSS_W,
            np.zeros((n, 5, 3)),  # fewer moments than nodes
        )  # fmt: skip
    with pytest.raises(TypeError):
        _second_order.couples(
            rot, g0, L, L, q0, q1, ramps, rpos, forces, positions, GAUSS_F, GAUSS_W, moments.T
        )
