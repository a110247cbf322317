"""The loads kernels (boomkit/_loads.c) against the sums their comments document.

Each kernel's sums are written out here in numpy, elementwise and in the kernel's order
(every float operation of numpy is the IEEE one), so the kernel must give them bit for
bit; the loads are also held to :func:`boomkit.statics._assemble` (the one formula the
tables are built from) and the responses to the section model's closed forms. One pose
alone gives what it gives in a batch, bit for bit, and bad input is refused with a
TypeError or ValueError.
"""

from __future__ import annotations

import dataclasses
import pickle
from collections.abc import Iterator
from dataclasses import dataclass

import numpy as np
import pytest
from conftest import ROOT

import boomkit
from boomkit import _loads, statics
from boomkit.loads import Context, ForcePerLength, LoadTerm, PointForceAt


@dataclass(frozen=True)
class _Pushes(LoadTerm):
    """What the bundled terms do not give: forces along their full vectors, point forces.

    On every link a force per length along its full vector (not only the part normal to
    the span), with a scale, and a point force on its body.
    """

    def forces(self, ctx: Context) -> Iterator[ForcePerLength | PointForceAt]:
        for k, link in enumerate(ctx.links):
            yield ForcePerLength(k, np.array([30.0, -20.0 * k, 45.0]), scale=0.7)
            yield PointForceAt(
                link.joint_id, link.axis * link.length * 0.4, np.array([5.0, 90.0, -40.0])
            )

    def describe(self) -> str:
        return "pushes"

    def columns(self) -> dict[str, float | None]:
        return {"pushes": 1.0}


#: Every kind of input: a payload, wind (normal forces per length), a tip force (a point
#: force), forces per length along their full vectors and point forces on every link.
LOAD = boomkit.Load(
    _Pushes(),
    payload=120.0,
    wind_pressure=300.0,
    wind_direction=(0.3, 1.0, 0.2),
    tip_force=(40.0, -70.0, 25.0),
)


@pytest.fixture(scope="module")
def drive_boom() -> boomkit.Boom:
    """The 36 m boom: tapered sections, a cylinder driving a joint."""
    return boomkit.load(ROOT / "urdf" / "boom_36m_4r.urdf")


def _poses(boom: boomkit.Boom, n: int, seed: int) -> np.ndarray:
    rng = np.random.default_rng(seed)
    return rng.uniform(
        np.maximum(boom.lower, -np.pi), np.minimum(boom.upper, np.pi), (n, boom.model.nv)
    )


def _rigid(engine, q):
    """What the kernels take: placements, joint wrenches, spans, the drives' forces."""
    case = engine.case
    liMi, oMi = engine.kinematics.placements(q)
    fext = statics.external_wrenches(case, oMi)
    _, _, wrench = engine.kinematics.statics(q, liMi, oMi, fext)
    spans = statics.current_spans(case, liMi)
    drives = engine.drives(wrench, liMi)
    return liMi, oMi, fext, wrench, spans, drives


# -- the documented sums, written out ----------------------------------------------------
def _back(R: np.ndarray, v: np.ndarray) -> np.ndarray:
    """Rᵀ v: (R[0,c] v0 + R[1,c] v1) + R[2,c] v2."""
    return (R[:, 0, :] * v[..., 0:1] + R[:, 1, :] * v[..., 1:2]) + R[:, 2, :] * v[..., 2:3]


def _turn(R: np.ndarray, v: np.ndarray) -> np.ndarray:
    """R v: (R[r,0] v0 + R[r,1] v1) + R[r,2] v2."""
    return (R[:, :, 0] * v[..., 0:1] + R[:, :, 1] * v[..., 1:2]) + R[:, :, 2] * v[..., 2:3]


def _per_length(R: np.ndarray, link, force: ForcePerLength) -> np.ndarray:
    v = np.broadcast_to(np.asarray(force.vector, dtype=float), (R.shape[0], 3))
    if force.normal:
        a = _turn(R, link.axis)
        along = (a[:, 0] * v[:, 0] + a[:, 1] * v[:, 1]) + a[:, 2] * v[:, 2]
        v = v - along[:, None] * a
    return _back(R, v) * force.scale


def _cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    return np.stack(
        [
            a[..., 1] * b[..., 2] - a[..., 2] * b[..., 1],
            a[..., 2] * b[..., 0] - a[..., 0] * b[..., 2],
            a[..., 0] * b[..., 1] - a[..., 1] * b[..., 0],
        ],
        axis=-1,
    )


def _product(u: np.ndarray, M: np.ndarray) -> np.ndarray:
    """The product u M summed row by row from the first term, as the kernels' product."""
    out = u[:, 0:1] * M[0]
    for i in range(1, M.shape[0]):
        out = out + u[:, i : i + 1] * M[i]
    return out


def _inputs(case, liMi, oMi, wrench, drives) -> list[np.ndarray]:
    """Every link's input row, as the loads kernel's comment says."""
    driven = {c.joint_id: i for i, c in enumerate(case.cylinders)}
    rows = []
    for t in case.tables:
        R = oMi[:, t.link.joint_id, :3, :3]
        parts = [_back(R, case.gravity)]
        for c in t.child_joints:
            through = wrench[:, c]
            if c in driven:
                through = through - drives.wrench[:, driven[c]]
            Rc = liMi[:, c, :3, :3]
            parts += [-_turn(Rc, through[:, :3]), -_turn(Rc, through[:, 3:])]
        line = np.zeros((R.shape[0], 3))
        for i, f in enumerate(t.line_forces):
            q = _per_length(R, t.link, f)
            line = q if i == 0 else line + q
        parts.append(line)
        parts += [_back(R, np.asarray(p.force, dtype=float)) for p in t.point_forces]
        for c, rod_end in t.drives:
            push = drives.force[:, c, None] * drives.direction[:, c]
            rot = liMi[:, case.cylinders[c].joint_id, :3, :3]
            parts.append(push if rod_end else -_turn(rot, push))
        rows.append(np.concatenate(parts, axis=1))
    return rows


# -- the loads kernel --------------------------------------------------------------------
@pytest.mark.parametrize("urdf", ["boom_24m_3r", "boom_36m_4r", "boom_52m_5rz"])
def test_load_inputs_and_packed_loads_are_the_documented_sums(urdf):
    """The inputs and packed loads of every link are the documented sums, bit for bit.

    Inputs: gravity, child wrenches less the cylinder's, line and point forces, pushes;
    the packed loads: their product with the link's matrix.
    """
    boom = boomkit.load(ROOT / "urdf" / f"{urdf}.urdf")
    engine = boom.engine(LOAD)
    case = engine.case
    assert case.line_forces and case.point_forces
    assert any(f.normal for f in case.line_forces) and not all(f.normal for f in case.line_forces)
    q = _poses(boom, 9, seed=1)
    liMi, oMi, _, wrench, spans, drives = _rigid(engine, q)
    inputs, block = statics.load_inputs(case, liMi, oMi, wrench, spans, drives)
    want = _inputs(case, liMi, oMi, wrench, drives)
    loads = statics.beam_loads(case, liMi, oMi, wrench, spans, drives)
    for k, row in enumerate(want):
        np.testing.assert_array_equal(inputs[:, case.kernel.inputs[k]], row)
        packing = case.kernel.packings[k]
        a, width = packing.packed
        tab = case.tabulated[k]
        np.testing.assert_array_equal(block[:, a : a + width], _product(row, tab.matrix))
        np.testing.assert_array_equal(loads[k].length, spans[:, k])
        np.testing.assert_array_equal(
            loads[k].positions, np.broadcast_to(tab.positions, (9, tab.count))
        )
        np.testing.assert_array_equal(
            loads[k].ramp_positions,
            np.broadcast_to(tab.ramp_positions, (9, tab.ramp_positions.size)),
        )


def test_kernel_loads_are_the_assembled_loads(drive_boom):
    """Each tabulated link's loads from the kernel are _assemble's of the same inputs (1e-12)."""
    engine = drive_boom.engine(LOAD)
    case = engine.case
    q = _poses(drive_boom, 7, seed=2)
    liMi, oMi, _, wrench, spans, drives = _rigid(engine, q)
    inputs, _ = statics.load_inputs(case, liMi, oMi, wrench, spans, drives)
    loads = statics.beam_loads(case, liMi, oMi, wrench, spans, drives)
    for k, t in enumerate(case.tables):
        points = liMi[:, list(t.child_joints)][..., :3, 3]
        want = statics._assemble(t, spans[:, k], inputs[:, case.kernel.inputs[k]], points)
        for f in dataclasses.fields(statics.LinkLoads):
            a, b = getattr(loads[k], f.name), getattr(want, f.name)
            assert a.shape == b.shape, f.name
            scale = max(float(np.abs(b).max(initial=0.0)), 1e-300)
            assert np.abs(a - b).max(initial=0.0) <= 1e-12 * scale, f.name


def test_external_wrenches_are_the_documented_sums(drive_boom):
    """Per force per length q L at the span's centre, per point force Rᵀ f at its point."""
    engine = drive_boom.engine(LOAD)
    case = engine.case
    q = _poses(drive_boom, 6, seed=3)
    _, oMi = engine.kinematics.placements(q)
    got = statics.external_wrenches(case, oMi)
    want = np.zeros_like(got)
    for f in case.line_forces:
        link = case.tables[f.link].link
        j = link.joint_id
        force = _per_length(oMi[:, j, :3, :3], link, f) * link.length
        want[:, j, :3] += force
        want[:, j, 3:] += _cross(link.axis * link.length / 2.0, force)
    for p in case.point_forces:
        force = _back(oMi[:, p.joint, :3, :3], np.asarray(p.force, dtype=float))
        want[:, p.joint, :3] += force
        want[:, p.joint, 3:] += _cross(np.asarray(p.point, dtype=float), force)
    np.testing.assert_array_equal(got, want)
    assert statics.external_wrenches(drive_boom.engine(boomkit.Load(payload=50)).case, oMi) is None


# -- the responses kernel ----------------------------------------------------------------
@pytest.mark.parametrize("key", [(), (0.25, 0.8)])
def test_responses_are_the_packed_loads_times_the_influence_matrices(drive_boom, key):
    """disp, rot: u I bit for bit; and the section model's own responses to the loads (1e-12)."""
    engine = drive_boom.engine(LOAD)
    case = engine.case
    q = _poses(drive_boom, 5, seed=4)
    liMi, oMi, _, wrench, spans, drives = _rigid(engine, q)
    loads = statics.beam_loads(case, liMi, oMi, wrench, spans, drives)
    points = statics.load_points(case, loads)
    responses = engine.responses(loads, points, spans, liMi, key, None)
    for k, (t, ld, r) in enumerate(zip(case.tables, loads, responses, strict=True)):
        a, width = case.kernel.packings[k].packed
        u = ld.__dict__["_packed"][0][:, a : a + width]
        flat = _product(u, engine.influence(k, key))
        half = flat.shape[1] // 2
        np.testing.assert_array_equal(r.disp, flat[:, :half].reshape(5, -1, 3))
        np.testing.assert_array_equal(r.rot, flat[:, half:].reshape(5, -1, 3))
        np.testing.assert_array_equal(r.x, np.broadcast_to(engine._sections(k, key), r.x.shape))
        disp, rot = t.stiffness.response_batch(
            ld.length[:, None],
            ld.q_root,
            ld.q_tip,
            ld.forces,
            ld.positions,
            ld.moments,
            ld.positions,
            r.x,
            ld.ramps,
            ld.ramp_positions,
        )
        for got, want in ((r.disp, disp), (r.rot, rot)):
            assert np.abs(got - want).max() <= 1e-12 * np.abs(want).max()


def test_unpacked_loads_respond_as_packed_ones(drive_boom):
    """Loads that are not the kernel's block (a selection) are packed: the same bits."""
    engine = drive_boom.engine(LOAD)
    q = _poses(drive_boom, 4, seed=6)
    state = engine.evaluate(q)
    plain = [ld.select(slice(None)) for ld in state.loads]
    assert all("_packed" not in ld.__dict__ for ld in plain)
    liMi, _ = engine.kinematics.placements(q)
    points = statics.load_points(engine.case, state.loads)
    a = engine.responses(state.loads, points, state.spans, liMi, (0.5,), None)
    b = engine.responses(plain, points, state.spans, liMi, (0.5,), None)
    for ra, rb in zip(a, b, strict=True):
        for x, y in zip(ra, rb, strict=True):
            np.testing.assert_array_equal(x, y)


# -- one pose, a batch -------------------------------------------------------------------
def test_one_pose_equals_its_batch_bit_for_bit(drive_boom):
    """Every kernel's numbers of a pose are the same alone and among others."""
    engine = drive_boom.engine(LOAD)
    case = engine.case
    q = _poses(drive_boom, 6, seed=7)

    def run(qq):
        liMi, oMi, fext, wrench, spans, drives = _rigid(engine, qq)
        inputs, block = statics.load_inputs(case, liMi, oMi, wrench, spans, drives)
        loads = statics.beam_loads(case, liMi, oMi, wrench, spans, drives)
        points = statics.load_points(case, loads)
        r = engine.responses(loads, points, spans, liMi, (0.3,), None)
        return [fext, inputs, block, *(a for resp in r for a in resp)]

    batch = run(q)
    for i in range(q.shape[0]):
        for a, b in zip(run(q[i : i + 1]), batch, strict=True):
            np.testing.assert_array_equal(a[0], b[i])


def test_no_poses(drive_boom):
    """An empty batch is no error: empty inputs, loads and responses."""
    engine = drive_boom.engine(LOAD)
    case = engine.case
    liMi, oMi, _, wrench, spans, drives = _rigid(engine, _poses(drive_boom, 2, seed=11))
    none = dataclasses.replace(
        drives, **{f.name: getattr(drives, f.name)[:0] for f in dataclasses.fields(drives)}
    )
    inputs, block = statics.load_inputs(case, liMi[:0], oMi[:0], wrench[:0], spans[:0], none)
    assert inputs.shape == (0, case.kernel.total) and block.shape == (0, case.kernel.width)
    assert statics.external_wrenches(case, oMi[:0]).shape == (0, case.model.njoints, 6)
    loads = statics.beam_loads(case, liMi[:0], oMi[:0], wrench[:0], spans[:0], none)
    points = statics.load_points(case, loads)
    for r in engine.responses(loads, points, spans[:0], liMi[:0], (), None):
        assert r.disp.shape[0] == r.rot.shape[0] == r.x.shape[0] == 0


# -- the loads as views ------------------------------------------------------------------
def test_kernel_loads_are_views_of_one_block_and_behave_as_loads(drive_boom):
    """Each field a view of the block, made when read; selections, replace and pickle work."""
    engine = drive_boom.engine(LOAD)
    q = _poses(drive_boom, 3, seed=8)
    loads = engine.evaluation(q).loads
    block = loads[0].__dict__["_packed"][0]
    assert all(ld.__dict__["_packed"][0] is block for ld in loads)
    assert "forces" not in loads[1].__dict__  # not made until read
    for ld in loads:
        for f in dataclasses.fields(statics.LinkLoads):
            assert np.shares_memory(getattr(ld, f.name), block), f.name
        assert isinstance(ld, statics.LinkLoads)
        copy = pickle.loads(pickle.dumps(ld))
        moved = dataclasses.replace(ld, q_root=ld.q_root * 2.0)
        for f in dataclasses.fields(statics.LinkLoads):
            np.testing.assert_array_equal(getattr(copy, f.name), getattr(ld, f.name))
            if f.name != "q_root":
                np.testing.assert_array_equal(getattr(moved, f.name), getattr(ld, f.name))
        np.testing.assert_array_equal(moved.q_root, ld.q_root * 2.0)
        np.testing.assert_array_equal(ld.select([2, 0]).forces, ld.forces[[2, 0]])


# -- bad input ---------------------------------------------------------------------------
def test_bad_input_is_refused_not_a_crash(drive_boom):
    """Wrong dtypes, layouts, shapes, counts or tables: TypeError or ValueError."""
    engine = drive_boom.engine(LOAD)
    case = engine.case
    kernel = case.kernel
    q = _poses(drive_boom, 2, seed=9)
    liMi, oMi, _, wrench, spans, drives = _rigid(engine, q)
    force, direction, held = drives.force, drives.direction, drives.wrench
    inputs, block = np.empty((2, kernel.total)), np.empty((2, kernel.width))

    def loads(**change):
        args = dict(
            liMi=liMi,
            oMi=oMi,
            wrench=wrench,
            spans=spans,
            force=force,
            direction=direction,
            held=held,
            index=kernel.index,
            values=kernel.values,
            inputs=inputs,
            block=block,
        )
        args.update(change)
        _loads.loads(*args.values())

    loads()  # as given, it runs
    with pytest.raises(TypeError, match="float64"):
        loads(liMi=liMi.astype(np.float32))
    with pytest.raises(TypeError, match="C-contiguous"):
        loads(oMi=np.asfortranarray(oMi))
    with pytest.raises(TypeError, match="writable"):
        frozen = block.copy()
        frozen.flags.writeable = False
        loads(block=frozen)
    with pytest.raises(ValueError, match="4, 4"):
        loads(liMi=liMi[..., :3, :].copy())
    with pytest.raises(ValueError, match="same shape"):
        loads(oMi=oMi[:1].copy())
    with pytest.raises(ValueError, match="wrench"):
        loads(wrench=wrench[:, 1:].copy())
    with pytest.raises(ValueError, match="inputs and block"):
        loads(inputs=np.empty(2 * kernel.total))
    with pytest.raises(TypeError, match="direction"):
        loads(direction=None)
    with pytest.raises(TypeError, match="all arrays or all None"):
        loads(force=None)
    with pytest.raises(TypeError, match="int64"):
        loads(index=kernel.index.astype(float))
    with pytest.raises(ValueError, match="counts say"):
        loads(index=kernel.index[:-1].copy())
    bad = kernel.index.copy()
    bad[5] = case.model.njoints  # the first link's joint
    with pytest.raises(ValueError, match="out of range"):
        loads(index=bad)
    bad = kernel.index.copy()
    bad[5 + 11] = kernel.values.size  # its matrix past the values
    with pytest.raises(ValueError, match="out of range"):
        loads(index=bad)
    with pytest.raises(ValueError, match="out of range"):
        loads(block=np.empty((2, kernel.width - 1)))
    with pytest.raises(TypeError, match="11"):
        _loads.loads(liMi, oMi)

    fext = np.empty((2, case.model.njoints, 6))
    index, values = kernel.external
    _loads.external(oMi, index, values, fext)
    with pytest.raises(ValueError, match="counts say"):
        _loads.external(oMi, index, values[:-1].copy(), fext)
    bad = index.copy()
    bad[2] = 0  # a force per length on the universe
    with pytest.raises(ValueError, match="out of range"):
        _loads.external(oMi, bad, values, fext)
    with pytest.raises(ValueError, match="fext"):
        _loads.external(oMi, index, values, fext[:1].copy())
    with pytest.raises(TypeError, match="4"):
        _loads.external(oMi, index, values)

    links = engine._fixed_links
    plan, values, count, _, _ = engine._response_plan((), links)
    u = block
    x, disp, rot = np.empty((2, count)), np.empty((2, count, 3)), np.empty((2, count, 3))
    _loads.responses(u, plan, values, disp, rot, x)
    with pytest.raises(ValueError, match="out of range"):
        bad = plan.copy()
        bad[0, 0] = u.shape[1]
        _loads.responses(u, bad, values, disp, rot, x)
    with pytest.raises(ValueError, match="out of range"):
        _loads.responses(u, plan, values[:-1].copy(), disp, rot, x)
    with pytest.raises(ValueError, match="n rows"):
        _loads.responses(u, plan, values, disp, rot, x[:1].copy())
    with pytest.raises(ValueError, match="disp"):
        _loads.responses(u, plan, values, disp[:, :-1].copy(), rot, x)
    with pytest.raises(TypeError, match="float64"):
        _loads.responses(u.astype(np.float32), plan, values, disp, rot, x)
    with pytest.raises(TypeError, match="6"):
        _loads.responses(u, plan, values)


def test_beam_loads_take_any_layout_of_their_arrays(drive_boom):
    """The wrappers hand the kernels C-contiguous copies: a Fortran-ordered input is the same."""
    engine = drive_boom.engine(LOAD)
    case = engine.case
    q = _poses(drive_boom, 3, seed=10)
    liMi, oMi, _, wrench, spans, drives = _rigid(engine, q)
    a = statics.load_inputs(case, liMi, oMi, wrench, spans, drives)
    b = statics.load_inputs(
        case,
        np.asfortranarray(liMi),
        np.asfortranarray(oMi),
        np.asfortranarray(wrench),
        spans.T.copy().T,
        drives,
    )
    for x, y in zip(a, b, strict=True):
        np.testing.assert_array_equal(x, y)
    np.testing.assert_array_equal(
        statics.external_wrenches(case, np.asfortranarray(oMi)),
        statics.external_wrenches(case, oMi),
    )


def _euler_written_out(tables, loads):
    """Each link's Euler ratio as its docstring writes it, sums left to right, pose by pose."""
    n = loads[0].length.shape[0]
    out = np.empty((n, len(loads)))
    for k, (t, ld) in enumerate(zip(tables, loads, strict=True)):
        ei = min(t.stiffness.EI, t.stiffness.EI_lateral)
        for i in range(n):
            L = float(ld.length[i])
            point = 0.0
            for f, a in zip(ld.forces[i, :, 0], ld.positions[i], strict=True):
                point += ((max(-float(f), 0.0) * 4.0) * float(a)) * float(a)
            point /= np.pi**2 * ei
            axial = (L * (float(ld.q_root[i, 0]) + float(ld.q_tip[i, 0]))) / 2.0
            if ld.ramps.shape[1]:
                total = 0.0
                for r, s in zip(ld.ramps[i, :, 0], ld.ramp_positions[i], strict=True):
                    total += (float(r) * (L - float(s))) * (L - float(s))
                axial = axial + total / 2.0
            out[i, k] = point + ((max(-axial, 0.0) * L) * L) / (7.837 * ei)
    return out


@pytest.mark.parametrize("name", ["boom_24m_3r", "boom_36m_4r", "boom_52m_5rz"])
def test_euler_ratios_are_their_formula_bit_for_bit(name):
    """The kernel's ratios are the formula summed left to right, every bundled boom, any pose."""
    import boomkit
    from boomkit.statics import euler_ratios

    boom = boomkit.load(ROOT / "urdf" / f"{name}.urdf")
    engine = boom.engine(boomkit.Load(line_mass=29.5, payload=300.0))
    rng = np.random.default_rng(17)
    q = rng.uniform(np.maximum(boom.lower, -1.5), np.minimum(boom.upper, 1.5), (40, boom.model.nv))
    ev = engine.evaluation(q)
    got = euler_ratios(engine.tables, ev.loads)  # from the kernel's block, no view made
    assert all("forces" not in ld.__dict__ for ld in ev.loads)
    np.testing.assert_array_equal(got, _euler_written_out(engine.tables, ev.loads))
    # The same loads as plain arrays take the other route: the same numbers.
    plain = [dataclasses.replace(ld) for ld in ev.loads]
    np.testing.assert_array_equal(euler_ratios(engine.tables, plain), got)
    assert (got > 0).any()
    one = euler_ratios(engine.tables, [ld.select(slice(7, 8)) for ld in ev.loads])
    np.testing.assert_array_equal(one[0], got[7])
    with pytest.raises(ValueError, match="one tuple per link"):
        _loads.euler(np.ones(2), 7.837, [], np.empty((1, 2)))
    with pytest.raises(ValueError, match="outside the block"):
        table = np.array([[0, 99, 0]], dtype=np.int64)
        _loads.euler_block(np.ones(1), 7.837, np.zeros((1, 10)), table, np.empty((1, 1)))


def test_tips_are_the_last_sections_and_the_sensors_bit_for_bit():
    """A state's tips, own tip rotations and sensor rotations: the responses' own numbers."""
    boom = boomkit.load(ROOT / "urdf" / "boom_36m_4r.urdf")
    engine = boom.engine()
    rng = np.random.default_rng(19)
    q = rng.uniform(np.maximum(boom.lower, -1.0), np.minimum(boom.upper, 1.0), (30, boom.model.nv))
    fractions = (0.25, 0.5, 1.0)
    state = engine.evaluate(q, sensor_fractions=fractions)
    ev = engine.evaluation(q)
    responses = engine.responses(ev.loads, ev.points, ev.spans, ev.liMi, fractions, None)
    for k, (at, r) in enumerate(zip(engine._sensor_at, responses, strict=True)):
        np.testing.assert_array_equal(state.tip_displacement[:, k], r.disp[:, -1])
        np.testing.assert_array_equal(state.tip_rotation_vector[:, k], r.rot[:, -1])
        np.testing.assert_array_equal(state.sensor_rotation[:, k], r.rot[:, at : at + 3])
    r, a = state.tip_rotation_vector, engine._axis_in_beam
    # numpy's reduction of three: left to right onto +0.
    want = ((r[..., 0] * a[:, 0] + r[..., 1] * a[:, 1]) + r[..., 2] * a[:, 2]) + 0.0
    np.testing.assert_array_equal(state.tip_rotation.view(np.uint64), want.view(np.uint64))
    n, nl = q.shape[0], len(engine.tables)
    outs = np.empty((n, nl, 3)), np.empty((n, nl, 3)), np.empty((n, nl)), np.empty((n, nl, 3, 3))
    with pytest.raises(ValueError, match="sections out of range"):
        _loads.tips(responses, engine._sensor_at_array + 999, engine._axis_in_beam, *outs)
    with pytest.raises(ValueError, match="one per link"):
        _loads.tips(responses[:1], engine._sensor_at_array, engine._axis_in_beam, *outs)


def test_a_packed_links_pose_is_its_loads_pose():
    """``at(i)`` of kernel-built loads reads the block's row: the fields of ``at`` of the views."""
    boom = boomkit.load(ROOT / "urdf" / "boom_52m_5rz.urdf")
    engine = boom.engine(boomkit.Load(line_mass=29.5))
    rng = np.random.default_rng(23)
    q = rng.uniform(np.maximum(boom.lower, -1.0), np.minimum(boom.upper, 1.0), (5, boom.model.nv))
    for ld in engine.evaluation(q).loads:
        plain = dataclasses.replace(ld)  # its own arrays, LinkLoads.at
        for i in (0, 4):
            got, want = ld.at(i), plain.at(i)
            assert got.length == want.length
            for name in ("q_root", "q_tip", "forces", "force_positions", "moments",
                         "moment_positions", "ramps", "ramp_positions"):  # fmt: skip
                np.testing.assert_array_equal(getattr(got, name), getattr(want, name))
