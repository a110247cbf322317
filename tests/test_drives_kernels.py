"""The drives' compiled kernels (boomkit/_drives.c) against what they document.

Each kernel is held to its sums written out in numpy elementwise (bit for bit, where the
kernel documents the order) or to closed forms and Pinocchio: the rigid cylinders, the
forces, the attachments carried by the bent links, the solved turns (the cylinder ends
exactly as long as its force needs), the forces on the deflected chain and the report.
One pose and a batch give the same bits; dead centre and out of reach are flagged, not
raised; bad input raises TypeError or ValueError.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest
from checks import cross_sums
from test_drives import COMPLIANT, MIXED, boom_urdf

import boomkit
from boomkit import _chain, _drives
from boomkit.drive_forces import _DEAD_CENTRE, _drive_table, drive_forces, rigid_cylinders
from boomkit.drives import LOST, TURN

#: The bundled booms with drives (one cylinder on the turret, compliant joints), and
#: test_drives' boom whose cylinders ride on bending links at both ends (three, or two
#: and a compliant joint).
BOOMS = ("urdf/boom_36m_4r.urdf", "urdf/boom_52m_5rz.urdf", "compliant", "mixed")


@pytest.fixture(scope="module", params=BOOMS)
def setup(request, tmp_path_factory):
    """An engine of a boom with drives and 40 seeded poses' evaluation."""
    if request.param.endswith(".urdf"):
        boom = boomkit.load(request.param)
    else:
        path = tmp_path_factory.mktemp("drives") / "drives.urdf"
        if request.param == "compliant":
            path.write_text(boom_urdf(cylinders=COMPLIANT))
        else:
            path.write_text(boom_urdf(cylinders=MIXED[0], compliances=MIXED[1]))
        boom = boomkit.load(path)
    engine = boom.engine()
    rng = np.random.default_rng(20)
    lower, upper = np.maximum(boom.lower, -np.pi), np.minimum(boom.upper, np.pi)
    # Away from the ranges' ends, where test_drives' cylinders near dead centre.
    q = rng.uniform(lower + 0.2 * (upper - lower), upper - 0.2 * (upper - lower), (40, lower.size))
    return boom, engine, engine.evaluation(q)


def _dot(a, b):
    """dot3 in the kernels' order: left to right onto +0."""
    return ((a[..., 0] * b[..., 0] + a[..., 1] * b[..., 1]) + a[..., 2] * b[..., 2]) + 0.0


_cross = cross_sums  # cross3 of _kernels.h


def _rotate(rot, v):
    """R v written out, (..., 3, 3) and (..., 3)."""
    return np.stack(
        [
            (rot[..., r, 0] * v[..., 0] + rot[..., r, 1] * v[..., 1]) + rot[..., r, 2] * v[..., 2]
            for r in range(3)
        ],
        axis=-1,
    )


def _rotate_back(rot, v):
    """Rᵀ v written out."""
    return _rotate(np.swapaxes(rot, -1, -2), v)


def test_rigid_cylinders_are_their_chords_written_out(setup):
    _, engine, ev = setup
    case = engine.case
    direction, length = rigid_cylinders(case, ev.liMi)
    for c, cyl in enumerate(case.cylinders):
        place = ev.liMi[:, cyl.joint_id]
        chord = _rotate(place[:, :3, :3], np.asarray(cyl.child_point, dtype=float))
        chord = chord + (place[:, :3, 3] - np.asarray(cyl.parent_point, dtype=float))
        ell = np.sqrt(_dot(chord, chord))
        np.testing.assert_array_equal(length[:, c], ell)
        np.testing.assert_array_equal(
            direction[:, c], _rotate_back(place[:, :3, :3], chord / ell[:, None])
        )
        # And the geometry itself: |B − A| in the parent's frame, by Pinocchio's action.
        for i in range(3):
            moved = pin.SE3(place[i]).act(np.asarray(cyl.child_point, dtype=float))
            assert np.isclose(length[i, c], np.linalg.norm(moved - cyl.parent_point), rtol=1e-15)


def test_drive_forces_are_their_sums_and_hold_the_torque(setup):
    _, engine, ev = setup
    case = engine.case
    direction, length = rigid_cylinders(case, ev.liMi)
    rod = np.broadcast_to(np.array([c.child_point for c in case.cylinders]), direction.shape)
    out = drive_forces(case, ev.wrench, direction, rod, length)
    axes = case.cylinder_axes[None]
    lever = _dot(direction, _cross(np.broadcast_to(axes, rod.shape), rod))
    torque = _dot(
        ev.wrench[:, [c.joint_id for c in case.cylinders], 3:], np.broadcast_to(axes, rod.shape)
    )
    np.testing.assert_array_equal(out.lever, lever)
    np.testing.assert_array_equal(out.force, torque / lever)
    push = out.force[..., None] * direction
    np.testing.assert_array_equal(out.wrench[..., :3], push)
    np.testing.assert_array_equal(out.wrench[..., 3:], _cross(rod, push))
    assert not out.dead.any()
    # The cylinder's moment about the joint axis is the joint's holding torque.
    np.testing.assert_allclose(_dot(out.wrench[..., 3:], axes), torque, rtol=1e-13)
    # A compliant joint holds its subspace's share of its wrench, summed in order.
    w = ev.wrench[:, [c.joint_id for c in case.compliances]]
    s = case.compliance_subspaces[None]
    expected = w[..., 0] * s[..., 0]
    for j in range(1, 6):
        expected = expected + w[..., j] * s[..., j]
    np.testing.assert_array_equal(out.torque, expected)
    # The same numbers as one kernel call on the rigid boom.
    rigid = engine.drive.forces(ev.wrench, ev.liMi)
    for name in ("force", "direction", "rod", "lever", "wrench", "torque", "rigid_length", "dead"):
        np.testing.assert_array_equal(getattr(rigid, name), getattr(out, name))


def test_dead_centre_is_flagged_with_a_zero_force(setup):
    _, engine, ev = setup
    case = engine.case
    direction, length = rigid_cylinders(case, ev.liMi[:4])
    rod = np.array(
        np.broadcast_to(np.array([c.child_point for c in case.cylinders]), direction.shape)
    )
    # Pose 1 points through its joint (along its rod end: no lever arm); pose 2 has its two
    # ends meeting (no direction at all); pose 3 is just above the threshold.
    direction[1, 0] = rod[1, 0] / np.linalg.norm(rod[1, 0])
    direction[2, 0] = np.nan
    out = drive_forces(case, ev.wrench[:4], direction, rod, length)
    assert out.dead[:, 0].tolist() == [False, True, True, False]
    assert out.force[1, 0] == 0.0 and out.force[2, 0] == 0.0
    # Finite placeholders (the direction of pose 2 is NaN, and so is its push).
    assert np.isfinite(out.force).all() and np.isfinite(out.wrench[[0, 1, 3]]).all()
    # The threshold: |lever| below a thousandth of the length.
    arm = np.cross(case.cylinder_axes[0], rod[3, 0])
    along = rod[3, 0] / np.linalg.norm(rod[3, 0])
    side = arm / np.linalg.norm(arm)
    for scale, dead in ((1.01, False), (0.99, True)):
        t = scale * _DEAD_CENTRE * length[3, 0] / np.linalg.norm(arm)
        d = np.sqrt(1.0 - t * t) * along + t * side
        direction[3, 0] = d
        assert drive_forces(case, ev.wrench[:4], direction, rod, length).dead[3, 0] == dead


def test_attachments_ride_their_sections_by_pinocchio(setup):
    _, engine, ev = setup
    rods, bases = engine.drive.points(ev.responses)
    case = engine.case
    for c, cyl in enumerate(case.cylinders):
        for end, point, joint, out in (
            (True, cyl.child_point, cyl.joint_id, rods),
            (False, cyl.parent_point, cyl.parent_joint, bases),
        ):
            k = engine.flex_index.get(joint)
            if k is None:  # on a rigid link: where the URDF puts it
                np.testing.assert_array_equal(out[:, c], np.broadcast_to(point, out[:, c].shape))
                continue
            t, site = engine.tables[k], engine.sites[k]
            i = [d for d in t.drives].index((c, end))
            at = len(site.child_joints) + len(site.frames) + i
            r = ev.responses[k]
            jRb = t.link.jRb
            for pose in range(5):
                v = jRb.T @ point - np.array([r.x[pose, at], 0.0, 0.0])
                rotation = pin.exp3(r.rot[pose, at])
                moved = r.disp[pose, at] + (rotation - np.eye(3)) @ v
                np.testing.assert_allclose(out[pose, c], point + jRb @ moved, rtol=0, atol=1e-14)


def test_strided_responses_read_as_their_copies(setup):
    _, engine, ev = setup
    rods, bases = engine.drive.points(ev.responses)
    assert not all(r.disp.flags.c_contiguous for r in ev.responses)  # views, read in place
    copies = [type(r)(*(np.array(a) for a in r)) for r in ev.responses]
    again = engine.drive.points(copies)
    np.testing.assert_array_equal(again[0], rods)
    np.testing.assert_array_equal(again[1], bases)


def _placed(engine, ev, transforms, c):
    """The driven joint's frame on the bent parent link, (n, 4, 4)."""
    cyl = engine.case.cylinders[c]
    at = engine.joint_site.get(cyl.joint_id)
    li = ev.liMi[:, cyl.joint_id]
    return li.copy() if at is None else transforms[at] @ li


def test_the_solved_turn_makes_the_cylinder_its_required_length(setup):
    _, engine, ev = setup
    transforms = dict(ev.chain[0])
    turns = engine.drive.turns(ev.responses, ev.liMi, transforms, ev.drives)
    rods, bases = engine.drive.points(ev.responses)
    case = engine.case
    for k, comp in enumerate(case.compliances):  # −τ/k, in that order
        np.testing.assert_array_equal(turns[comp.joint_id], -ev.drives.torque[:, k] / comp.k)
    for c, cyl in enumerate(case.cylinders):
        theta = turns[cyl.joint_id]
        assert transforms[(TURN, cyl.joint_id)] is theta
        assert not transforms[(LOST, cyl.joint_id)].any()
        place = _placed(engine, ev, transforms, c)
        _chain.turn_joint(place, engine.subspace[cyl.joint_id], theta)
        end = np.einsum("nij,nj->ni", place[:, :3, :3], rods[:, c]) + place[:, :3, 3]
        got = np.linalg.norm(end - bases[:, c], axis=1)
        required = ev.drives.rigid_length[:, c] - ev.drives.force[:, c] / cyl.stiffness
        np.testing.assert_allclose(got, required, rtol=1e-13)
        # The root near 0: within the bending, not the far side of the joint.
        assert np.all(np.abs(theta) < 0.1)


def test_out_of_reach_and_dead_centre_turn_by_a_placeholder_zero(setup):
    _, engine, ev = setup
    drives = ev.drives
    force = drives.force.copy()
    dead = drives.dead.copy()
    force[3, 0] = (
        1e3 * drives.rigid_length[3, 0] * engine.case.cylinders[0].stiffness
    )  # cannot shorten that far
    dead[5, 0] = True
    changed = type(drives)(**{**drives.__dict__, "force": force, "dead": dead})
    transforms = dict(ev.chain[0])
    turns = engine.drive.turns(ev.responses, ev.liMi, transforms, changed)
    j = engine.case.cylinders[0].joint_id
    lost = transforms[(LOST, j)]
    assert lost.dtype == bool and np.flatnonzero(lost).tolist() == [3]
    assert turns[j][3] == 0.0 and turns[j][5] == 0.0
    keep = np.setdiff1d(np.arange(force.shape[0]), [3, 5])
    np.testing.assert_array_equal(turns[j][keep], ev.chain[0][(TURN, j)][keep])
    # The report names them: out of reach, dead centre.
    state = engine.batch_state(
        type(ev)(**{**ev.__dict__, "drives": changed, "chain": (transforms, *ev.chain[1:])})
    )
    assert state.cylinder_refusal[3, 0] == 2 and state.cylinder_refusal[5, 0] == 1
    assert (np.delete(state.cylinder_refusal[:, 0], [3, 5]) == 0).all()


def test_forces_on_the_deflected_chain_are_their_chords(setup):
    _, engine, ev = setup
    chain = ev.chain
    out = engine.drive.forces(ev.wrench, ev.liMi, chain, ev.responses)
    rods, bases = engine.drive.points(ev.responses)
    oD = chain[1]
    for c, cyl in enumerate(engine.case.cylinders):
        Mi, Mp = oD[:, cyl.joint_id], oD[:, cyl.parent_joint]
        # The documented sums: rel = oD_i⁻¹ oD_p, then B − (R A + t), normalised.
        rel = np.stack(
            [
                np.stack(
                    [
                        (Mi[:, 0, r] * Mp[:, 0, col] + Mi[:, 1, r] * Mp[:, 1, col])
                        + Mi[:, 2, r] * Mp[:, 2, col]
                        for col in range(3)
                    ],
                    axis=-1,
                )
                for r in range(3)
            ],
            axis=1,
        )
        t = _rotate_back(Mi[:, :3, :3], Mp[:, :3, 3] - Mi[:, :3, 3])
        chord = rods[:, c] - (_rotate(rel, bases[:, c]) + t)
        np.testing.assert_array_equal(
            out.direction[:, c], chord / np.sqrt(_dot(chord, chord))[:, None]
        )
        # Independently: the world chord of the two bent ends, in the driven joint's frame.
        world = (
            np.einsum("nij,nj->ni", Mi[:, :3, :3], rods[:, c])
            + Mi[:, :3, 3]
            - np.einsum("nij,nj->ni", Mp[:, :3, :3], bases[:, c])
            - Mp[:, :3, 3]
        )
        local = np.einsum("nji,nj->ni", Mi[:, :3, :3], world)
        np.testing.assert_allclose(
            out.direction[:, c], local / np.linalg.norm(local, axis=1)[:, None], rtol=0, atol=1e-14
        )
    np.testing.assert_array_equal(out.rod, rods)
    np.testing.assert_array_equal(out.rigid_length, rigid_cylinders(engine.case, ev.liMi)[1])
    again = drive_forces(engine.case, ev.wrench, out.direction, out.rod, out.rigid_length)
    for name in ("force", "lever", "wrench", "torque", "dead"):
        np.testing.assert_array_equal(getattr(out, name), getattr(again, name))


def test_report_is_its_formulas(setup):
    _, engine, ev = setup
    force, length, stroke, turns, lever, codes = engine.drive.report(ev)
    d = ev.drives
    stiffness = np.array([c.stiffness for c in engine.case.cylinders])
    np.testing.assert_array_equal(stroke, -d.force / stiffness)
    np.testing.assert_array_equal(length, d.rigid_length + (-d.force / stiffness))
    assert force is d.force and lever is d.lever
    assert codes.dtype == np.int8 and not codes.any()
    expected = np.zeros_like(turns)
    for cyl in engine.case.cylinders:
        expected[:, engine.column[cyl.joint_id]] = ev.chain[0][(TURN, cyl.joint_id)]
    for k, comp in enumerate(engine.case.compliances):
        expected[:, engine.column[comp.joint_id]] = -d.torque[:, k] / comp.k
    np.testing.assert_array_equal(turns, expected)


FIELDS = ("force", "direction", "rod", "lever", "wrench", "torque", "rigid_length", "dead")


def _pose(ev, i):
    """Pose i of an evaluation, as views into the batch's arrays."""
    from boomkit.theories.iterates import take_drives

    keep = slice(i, i + 1)
    transforms = {k: v[keep] for k, v in ev.chain[0].items()}
    return type(ev)(
        **{
            **ev.__dict__,
            "q": ev.q[keep],
            "liMi": ev.liMi[keep],
            "wrench": ev.wrench[keep],
            "responses": [type(r)(*(a[keep] for a in r)) for r in ev.responses],
            "chain": (transforms, *(a[keep] for a in ev.chain[1:])),
            "drives": take_drives(ev.drives, keep),
        }
    )


def test_one_pose_is_the_batch_bit_for_bit(setup):
    """Every drive kernel on one pose's inputs gives that pose's bits of the batch."""
    _, engine, ev = setup
    drive = engine.drive
    whole = {
        "rigid": drive.forces(ev.wrench, ev.liMi),
        "bent": drive.forces(ev.wrench, ev.liMi, ev.chain, ev.responses),
        "points": drive.points(ev.responses),
        "turns": drive.turns(ev.responses, ev.liMi, dict(ev.chain[0]), ev.drives),
        "report": drive.report(ev),
    }
    for i in range(0, ev.q.shape[0], 3):
        one = _pose(ev, i)
        for key, got in (
            ("rigid", drive.forces(one.wrench, one.liMi)),
            ("bent", drive.forces(one.wrench, one.liMi, one.chain, one.responses)),
        ):
            for name in FIELDS:
                np.testing.assert_array_equal(getattr(got, name)[0], getattr(whole[key], name)[i])
        for a, b in zip(drive.points(one.responses), whole["points"], strict=True):
            np.testing.assert_array_equal(a[0], b[i])
        turns = drive.turns(one.responses, one.liMi, dict(one.chain[0]), one.drives)
        assert turns.keys() == whole["turns"].keys()
        for j, t in turns.items():
            np.testing.assert_array_equal(t[0], whole["turns"][j][i])
        for a, b in zip(drive.report(one), whole["report"], strict=True):
            np.testing.assert_array_equal(a[0], b[i])


def _forces_args(engine, ev):
    table = _drive_table(engine.case)
    n, m = ev.wrench.shape[0], table.m
    direction, length = rigid_cylinders(engine.case, ev.liMi)
    rod = np.ascontiguousarray(np.broadcast_to(table.fixed[0], direction.shape))
    return [
        ev.wrench,
        table.axes,
        table.joints,
        table.compliant,
        table.subspaces,
        _DEAD_CENTRE,
        direction,
        rod,
        length,
        *table.outputs(n),
    ], (n, m)


def test_bad_input_raises_type_or_value_errors(setup):
    _, engine, ev = setup
    args, (n, m) = _forces_args(engine, ev)
    _drives.forces(*args)  # as given: fine
    bad = [
        (0, ev.wrench.astype(np.float32), TypeError),  # wrong dtype
        (0, ev.wrench[:, :, :3].copy(), ValueError),  # wrong shape
        (2, args[2].astype(np.int32), TypeError),  # indices not int64
        (2, args[2] + 100, ValueError),  # a joint out of range
        (5, "a thousandth", TypeError),
        (6, args[6][:, :, :2].copy(), ValueError),
        (9, np.empty((n, 2 * m))[:, ::2], TypeError),  # output not contiguous
        (9, np.empty((n, m)).astype(int), TypeError),
        (13, np.empty((n, m)), TypeError),  # flags not bool
        (13, np.empty((n, m), dtype=bool)[:0], ValueError),
    ]
    for index, value, error in bad:
        given = list(args)
        given[index] = value
        with pytest.raises(error):
            _drives.forces(*given)
    with pytest.raises(TypeError):
        _drives.forces(*args[:-1])
    with pytest.raises(TypeError):
        _drives.cylinders(
            ev.liMi.astype(np.float32), args[2], _drive_table(engine.case).fixed, args[6], args[8]
        )
    with pytest.raises(ValueError):
        _drives.cylinders(ev.liMi[0], args[2], _drive_table(engine.case).fixed, args[6], args[8])
    drive = engine.drive
    rod, base = np.empty((n, m, 3)), np.empty((n, m, 3))
    fixed = _drive_table(engine.case).fixed
    with pytest.raises(ValueError):  # a response of another batch
        drive_responses = [type(r)(*(a[:1] for a in r)) for r in ev.responses]
        _drives.points(drive_responses, drive._slots, drive._geometry, fixed, rod, base)
    with pytest.raises(TypeError):  # not a response
        _drives.points([None] * len(ev.responses), drive._slots, drive._geometry, fixed, rod, base)
    with pytest.raises(ValueError):  # a site beyond its link
        slots = drive._slots.copy()
        slots[:, 1] = 1000
        _drives.points(ev.responses, slots, drive._geometry, fixed, rod, base)
    table = _drive_table(engine.case)
    d = ev.drives
    turns_args = [
        ev.responses,
        drive._slots,
        drive._geometry,
        fixed,
        ev.liMi,
        table.joints,
        [np.zeros((n, 4, 4))] * m,
        table.axes,
        d.force,
        d.rigid_length,
        d.dead,
        drive._stiffness,
        d.torque,
        drive._k,
        np.empty((m, n)),
        np.empty((m, n), dtype=bool),
        np.empty((table.mc, n)),
    ]
    _drives.turns(*turns_args)
    for index, value, error in (
        (6, [np.zeros((n, 3, 4))] * m, ValueError),  # a section of another shape
        (6, [np.zeros((n, 4, 4), dtype=np.float32)] * m, TypeError),
        (6, [None] * (m + 1), ValueError),  # not one per cylinder
        (10, d.dead.astype(float), TypeError),
        (14, np.empty((m, n + 1)), ValueError),
    ):
        given = list(turns_args)
        given[index] = value
        with pytest.raises(error):
            _drives.turns(*given)
    with pytest.raises(TypeError):  # the turns of a report as float32
        changed = dict(ev.chain[0])
        j = engine.case.cylinders[0].joint_id
        changed[(TURN, j)] = changed[(TURN, j)].astype(np.float32)
        drive.report(type(ev)(**{**ev.__dict__, "chain": (changed, *ev.chain[1:])}))


def test_no_poses_give_empty_answers(setup):
    _, engine, ev = setup
    none = slice(0, 0)
    liMi, wrench = ev.liMi[none], ev.wrench[none]
    responses = [type(r)(*(a[none] for a in r)) for r in ev.responses]
    m, mc = len(engine.case.cylinders), len(engine.case.compliances)
    rigid = engine.drive.forces(wrench, liMi)
    assert rigid.force.shape == (0, m) and rigid.torque.shape == (0, mc)
    chain = (dict(ev.chain[0]), ev.chain[1][none], *ev.chain[2:])
    assert engine.drive.forces(wrench, liMi, chain, responses).direction.shape == (0, m, 3)
    assert engine.drive.points(responses)[0].shape == (0, m, 3)
    transforms = {k: v[none] for k, v in ev.chain[0].items()}
    turns = engine.drive.turns(responses, liMi, transforms, rigid)
    assert all(t.shape == (0,) for t in turns.values()) and len(turns) == m + mc
