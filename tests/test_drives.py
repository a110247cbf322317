"""Cylinder-driven and compliant joints: statics by hand, closed forms, OpenSees FE."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import numpy as np
import pytest

import boomkit
from boomkit.compensation import compensate

G = 9.81  # [m/s²]

#: (name, span [m], mass [kg], EI, EI_lateral [N·m²], EA [N], GJ [N·m²], height, width [m]).
SECTIONS = [
    ("boom1", 8.0, 1758.0, 5.12e8, 2.06e8, 5.03e9, 1.71e8, 0.8, 0.5),
    ("boom2", 7.0, 942.0, 1.84e8, 7.76e7, 3.08e9, 6.22e7, 0.6, 0.4),
    ("boom3", 6.0, 520.0, 7.1e7, 3.2e7, 1.9e9, 2.6e7, 0.45, 0.3),
]
#: Cylinders: joint, base on the link before (the turret for j1), rod on the joint's own
#: link, each in that link's frame (x along the span from its joint, z up in the
#: luffing plane) [m]; oil-column stiffness [N/m] of the compliant variant.
CYLINDERS = [
    ("j1", (0.9, 0.0, -1.3), (2.2, 0.0, -0.45), 9.0e7),
    ("j2", (6.0, 0.0, 0.5), (-0.5, 0.0, 0.45), 4.0e7),
    ("j3", (5.2, 0.0, 0.4), (-0.45, 0.0, 0.4), 2.5e7),
]


def boom_urdf(
    cylinders: Sequence[tuple[str, tuple, tuple, float | None]] = (),
    compliances: Sequence[tuple[str, float]] = (),
    scale: float = 1.0,
) -> str:
    """A three-section planar boom on a rigid slewing turret, with drives.

    ``scale`` multiplies every stiffness (the links', the cylinders', the compliances').
    """
    parts = [
        '<?xml version="1.0"?>\n<robot name="drives">',
        '<link name="base_link"/>',
        '<joint name="slew" type="revolute"><parent link="base_link"/><child link="turret"/>'
        '<origin xyz="0 0 0"/><axis xyz="0 0 1"/>'
        '<limit lower="-6.3" upper="6.3" effort="1" velocity="1"/></joint>',
        '<link name="turret"><inertial><origin xyz="0 0 -0.8"/><mass value="1000"/>'
        '<inertia ixx="400" ixy="0" ixz="0" iyy="400" iyz="0" izz="400"/></inertial></link>',
    ]
    parent, at = "turret", 0.0
    # Where the cylinders below hold their joints (dead centre near −150° at j2, j3).
    limits = {"j1": (-0.1, 1.6), "j2": (-2.2, 0.0), "j3": (-2.2, 0.0)}
    for i, (name, L, m, ei, eil, ea, gj, h, w) in enumerate(SECTIONS):
        joint = f"j{i + 1}"
        lo, hi = limits[joint]
        parts.append(
            f'<joint name="{joint}" type="revolute"><parent link="{parent}"/>'
            f'<child link="{name}"/><origin xyz="{at} 0 0"/><axis xyz="0 -1 0"/>'
            f'<limit lower="{lo}" upper="{hi}" effort="1" velocity="1"/></joint>'
        )
        parts.append(
            f'<link name="{name}"><inertial><origin xyz="{L / 2} 0 0"/><mass value="{m}"/>'
            '<inertia ixx="10" ixy="0" ixz="0" iyy="1000" iyz="0" izz="1000"/></inertial>'
            f'<visual><origin xyz="{L / 2} 0 0"/><geometry><box size="{L} {w} {h}"/>'
            "</geometry></visual>"
            f'<beam EI="{ei * scale}" EI_lateral="{eil * scale}" EA="{ea * scale}" '
            f'GJ="{gj * scale}"/></link>'
        )
        parent, at = name, L
    parts.append(
        f'<joint name="tip_joint" type="fixed"><parent link="{parent}"/>'
        f'<child link="tip"/><origin xyz="{at} 0 0"/></joint><link name="tip"/>'
    )
    for joint, base, rod, k in cylinders:
        stiffness = "" if k is None else f' stiffness="{k * scale}"'
        parts.append(
            f'<cylinder joint="{joint}" parent_xyz="{" ".join(map(str, base))}" '
            f'child_xyz="{" ".join(map(str, rod))}"{stiffness}/>'
        )
    for joint, k in compliances:
        parts.append(f'<compliance joint="{joint}" k="{k * scale}"/>')
    parts.append("</robot>")
    return "\n".join(parts)


def _load(tmp_path: Path, name: str = "drives.urdf", **kwargs) -> boomkit.Boom:
    path = tmp_path / name
    path.write_text(boom_urdf(**kwargs))
    return boomkit.load(path)


RIGID = [(j, a, b, None) for j, a, b, _ in CYLINDERS]
COMPLIANT = list(CYLINDERS)
#: Two cylinders and a compliant third joint (a worm drive, say).
MIXED = (CYLINDERS[:2], [("j3", 4.0e6)])


def _rotation_y(angle: float) -> np.ndarray:
    """A turn about −y by ``angle`` (the URDF's joint axis) on (x, z): x → (cos, sin)."""
    c, s = np.cos(angle), np.sin(angle)
    return np.array([[c, -s], [s, c]])


def _planar(q: Sequence[float]) -> list[tuple[np.ndarray, np.ndarray]]:
    """Each joint j1..j3's origin and its frame's rotation in the (x, z) plane (slew 0)."""
    out, origin, angle = [], np.zeros(2), 0.0
    for (_, L, *_rest), qi in zip(SECTIONS, q[1:], strict=True):
        angle += qi
        out.append((origin.copy(), _rotation_y(angle)))
        origin = origin + _rotation_y(angle) @ np.array([L, 0.0])
    return out


def _cross2(a: np.ndarray, b: np.ndarray) -> float:
    """z-less planar cross product with the −y axis: the moment about −y of force b at a."""
    # (−y) · (a × b) for a, b in the x–z plane = a_x b_z − a_z b_x.
    return float(a[0] * b[1] - a[1] * b[0])


def test_cylinder_forces_and_pin_by_hand(tmp_path):
    """F = τ / lever, τ from the links' weights by hand; the pin carries forces only.

    Each link's loads hold no moment about its joint axis (the cylinder carries the
    torque), and their resultant is the pin's force: the joint's wrench less the push.
    """
    boom = _load(tmp_path, cylinders=RIGID)
    q = np.radians([0.0, 35.0, -50.0, -40.0])
    state = boom.pose(q)
    frames = _planar(q)
    g = np.array([0.0, -G])
    for i, (joint, base, rod, _) in enumerate(RIGID):
        origin, rot = frames[i]
        # τ about −y of the weights outboard of the joint, each at its span's middle.
        tau = sum(
            _cross2(o + r @ np.array([SECTIONS[k][1] / 2, 0.0]) - origin, SECTIONS[k][2] * g)
            for k, (o, r) in enumerate(frames)
            if k >= i
        )
        # The support holds them: the holding torque is minus that.
        tau = -tau
        if i == 0:
            a = np.array([base[0], base[2]])
        else:
            po, pr = frames[i - 1]
            a = po + pr @ np.array([base[0], base[2]])
        b = origin + rot @ np.array([rod[0], rod[2]])
        d = (b - a) / np.linalg.norm(b - a)
        r = b - origin
        lever = float(d @ np.array([-r[1], r[0]]))  # d · ((−y) × r)
        cylinder = state.cylinders[i]
        assert cylinder.joint == joint
        assert state.static_torque[i + 1] == pytest.approx(tau, rel=1e-9)  # RNEA's, as before
        assert cylinder.force == pytest.approx(tau / lever, rel=1e-9)
        assert cylinder.length == pytest.approx(np.linalg.norm(b - a), rel=1e-12)
    for k, link in enumerate(state.links):
        force, moment = _resultant(link.load)
        # In the beam frame z is the joint axis: no moment about it at the pin.
        assert abs(moment[2]) < 1e-8 * np.abs(force).max() * SECTIONS[k][1]
        # The pin's force: the joint's wrench less the cylinder's push.
        cyl = state.cylinders[k]
        pin_force = state.joint_wrench[k + 1, :3]  # joint frame
        oMj = state.oMi_rigid[k + 2]
        jRb = boom.flex_links[k].jRb
        rod = np.array(CYLINDERS[k][2])
        place = oMj[:3, :3]
        # d in the joint frame, from the rigid attachments.
        base_w = _base_world(state, k, CYLINDERS[k][1])
        rod_w = place @ rod + oMj[:3, 3]
        d = place.T @ (rod_w - base_w) / np.linalg.norm(rod_w - base_w)
        expected = -(pin_force - cyl.force * d) @ jRb
        assert np.allclose(force, expected, rtol=0, atol=1e-8 * np.abs(expected).max())


def _base_world(state, k: int, base) -> np.ndarray:
    """The base attachment of cylinder k in the base frame (on the link before)."""
    oM = state.oMi_rigid[k + 1]
    return oM[:3, :3] @ np.array(base) + oM[:3, 3]


def _resultant(load) -> tuple[np.ndarray, np.ndarray]:
    """Resultant force and moment about the root of a cantilever's loads, beam frame."""
    L = load.length
    q0, q1 = load.q_root, load.q_tip
    force = (q0 + q1) * L / 2 + load.forces.sum(axis=0)
    # ∫ x q(x) dx of the linear load, and the point forces' moments.
    first = q0 * L * L / 6 + q1 * L * L / 3
    axis = np.array([1.0, 0.0, 0.0])
    moment = np.cross(axis, first) + load.moments.sum(axis=0)
    for x, f in zip(load.force_positions, load.forces, strict=True):
        moment = moment + np.cross(x * axis, f)
    return force, moment


def test_without_cylinders_the_clamp_carries_the_joint_torque(tmp_path):
    """The same check on the moment-driven boom: the loads' moment about the axis is −τ."""
    boom = _load(tmp_path)
    q = np.radians([0.0, 35.0, -50.0, -40.0])
    state = boom.pose(q)
    for k, link in enumerate(state.links):
        _, moment = _resultant(link.load)
        assert moment[2] == pytest.approx(-state.static_torque[k + 1], rel=1e-9)


def _attachment(boom, state, joint_id: int, point) -> np.ndarray:
    """A point of joint ``joint_id``'s frame on its bent link, base frame (section_frames)."""
    link = next((f for f in boom.flex_links if f.joint_id == joint_id), None)
    if link is None:
        place = state.oMi_deflected[joint_id]
        return place[:3, :3] @ np.asarray(point) + place[:3, 3]
    x = float(np.clip(np.asarray(point) @ link.axis, 0.0, link.length))
    frame = boom.section_frames(state, link.name, x)[0]
    offset = link.jRb.T @ (np.asarray(point) - x * link.axis)  # in the section's axes
    return frame[:3, :3] @ offset + frame[:3, 3]


def test_cylinder_between_the_bent_links_is_its_rigid_length_less_force_over_k(tmp_path):
    """The joint turns until the cylinder between the bent links is ℓ₀ − F/K.

    The base on the bent parent link and the rod end on the bent child are placed here
    by Boom.section_frames, independently of the engine's composition.
    """
    for cylinders in (RIGID, COMPLIANT):
        boom = _load(tmp_path, cylinders=cylinders)
        for q_deg in ((0, 5, -5, -5), (0, 60, -40, -30), (0, 75, -110, -80)):
            state = boom.pose(np.radians(q_deg))
            for c, cyl, spec in zip(
                state.cylinders, boom.boom_model.cylinders, cylinders, strict=True
            ):
                k = np.inf if spec[3] is None else spec[3]
                rod = _attachment(boom, state, cyl.joint_id, cyl.child_point)
                base = _attachment(boom, state, cyl.parent_joint, cyl.parent_point)
                rigid_rod = state.oMi_rigid[cyl.joint_id] @ np.append(cyl.child_point, 1)
                rigid_base = state.oMi_rigid[cyl.parent_joint] @ np.append(cyl.parent_point, 1)
                length0 = np.linalg.norm(rigid_rod[:3] - rigid_base[:3])
                assert np.linalg.norm(rod - base) == pytest.approx(length0 - c.force / k, abs=1e-12)
                assert c.length == pytest.approx(length0 - c.force / k, abs=1e-12)
                assert c.stroke_change == pytest.approx(-c.force / k, abs=1e-12)
                assert abs(c.joint_turn) > 1e-5  # the bending alone turns it


def test_compliant_joint_turns_by_torque_over_k_carried_to_the_endpoint(tmp_path):
    """δθ = −τ/k about the joint axis: the boom beyond turns rigidly about the bent joint."""
    k = 3.0e7
    q = np.radians([0.0, 30.0, -45.0, -20.0])
    plain = _load(tmp_path, "plain.urdf").pose(q)
    boom = _load(tmp_path, compliances=[("j2", k)])
    state = boom.pose(q)
    tau = state.static_torque[2]
    assert tau == pytest.approx(plain.static_torque[2], rel=1e-12)
    turn = -tau / k
    assert state.compliances[0].joint_turn == pytest.approx(turn, rel=1e-12)
    assert state.compliances[0].torque == pytest.approx(tau, rel=1e-12)
    oMj = plain.oMi_deflected[3]  # j2's
    axis = oMj[:3, :3] @ np.array([0.0, -1.0, 0.0])
    arm = plain.endpoint_deflected - oMj[:3, 3]
    turned = _turned(arm, axis, turn)
    assert np.allclose(state.endpoint_deflected, oMj[:3, 3] + turned, rtol=0, atol=1e-12)
    # To first order δp = δθ · a × (p − J) (centimetres here), to within ½ δθ² |p − J|.
    first = turn * np.cross(axis, arm)
    assert np.linalg.norm(first) > 1e-2
    miss = np.linalg.norm(state.endpoint_deflected - plain.endpoint_deflected - first)
    assert miss < 0.5 * turn**2 * np.linalg.norm(arm) * (1 + 1e-6)


def _turned(arm: np.ndarray, axis: np.ndarray, angle: float) -> np.ndarray:
    """Rodrigues: ``arm`` turned by ``angle`` about the unit ``axis``."""
    return (
        arm * np.cos(angle)
        + np.cross(axis, arm) * np.sin(angle)
        + axis * (axis @ arm) * (1 - np.cos(angle))
    )


def test_slewing_gear_compliance_under_wind(tmp_path):
    """A compliant slew under a side wind: the bent boom turned by −τ/k about the slew axis."""
    k = 2.0e7
    load = boomkit.Load(wind_pressure=250)
    q = np.radians([0.0, 20.0, -30.0, -10.0])
    plain = _load(tmp_path, "plain.urdf").pose(q, load=load)
    state = _load(tmp_path, compliances=[("slew", k)]).pose(q, load=load)
    turn = -state.static_torque[0] / k
    assert abs(turn) > 1e-4
    assert state.compliances[0].joint_turn == pytest.approx(turn, rel=1e-12)
    expected = _turned(plain.endpoint_deflected, np.array([0.0, 0.0, 1.0]), turn)
    assert np.allclose(state.endpoint_deflected, expected, rtol=0, atol=1e-12)


def test_compliance_turn_by_finite_differences_of_the_flexibility(tmp_path):
    """The endpoint's rate with the flexibility 1/k of a stiff joint is −τ · a × (p − J).

    By central differences.
    """
    q = np.radians([0.0, 50.0, -70.0, -40.0])
    plain = _load(tmp_path, "plain.urdf").pose(q)
    tau = plain.static_torque[3]
    c, h = 1e-9, 2e-10  # flexibility 1/k [rad/(N·m)]
    ends = [
        _load(tmp_path, f"f{i}.urdf", compliances=[("j3", 1.0 / f)]).pose(q).endpoint_deflected
        for i, f in enumerate((c - h, c + h))
    ]
    rate = (ends[1] - ends[0]) / (2 * h)
    oMj = plain.oMi_deflected[4]
    axis = oMj[:3, :3] @ np.array([0.0, -1.0, 0.0])
    expected = -tau * np.cross(axis, plain.endpoint_deflected - oMj[:3, 3])
    assert np.linalg.norm(rate - expected) < 1e-3 * np.linalg.norm(expected)


def test_batch_equals_single_poses(tmp_path):
    """The vectorised engine gives every pose's drives as pose by pose."""
    cylinders, compliances = MIXED
    boom = _load(tmp_path, cylinders=cylinders, compliances=compliances)
    rng = np.random.default_rng(19)
    q = np.column_stack(
        [
            rng.uniform(-1, 1, 6),
            rng.uniform(0.0, 1.4, 6),
            rng.uniform(-2.0, -0.1, 6),
            rng.uniform(-2.0, -0.1, 6),
        ]
    )
    for theory in ("linear", "second-order"):
        batch = boom.engine(boomkit.Load(), theory=theory).evaluate(q)
        for i in range(q.shape[0]):
            one = boom.pose(q[i], theory=theory)
            assert np.allclose(batch.endpoint_deflected[i], one.endpoint_deflected, atol=1e-9)
            assert np.allclose(batch.cylinder_force[i], [c.force for c in one.cylinders], rtol=1e-9)
            turns = [0.0, *(c.joint_turn for c in one.cylinders), one.compliances[0].joint_turn]
            assert np.allclose(batch.joint_turn[i], turns, rtol=1e-9, atol=1e-15)


def test_exact_compensation_converges_with_drives(tmp_path):
    """Compensation through the engine lands on the target with a cylinder and a compliance."""
    cylinders, compliances = MIXED
    boom = _load(tmp_path, cylinders=cylinders, compliances=compliances)
    q = np.radians([0.0, 40.0, -60.0, -30.0])
    for theory in ("linear", "second-order"):
        comp = compensate(boom, q, "exact", theory=theory)
        assert comp.residual < 1e-6
        landed = boom.pose(comp.q_command, theory=theory).endpoint_deflected
        assert np.linalg.norm(landed - boom.pose(q).endpoint_rigid) < 1e-6


# -- against the OpenSees frame --------------------------------------------------------
fe_opensees = pytest.importorskip(
    "fe_opensees", reason="OpenSeesPy needs Debian's libblas3 and liblapack3"
)

ELEMENTS = 16
POSES = {
    "extended": (0, 5, -5, -5),
    "raised": (0, 60, -40, -30),
    "folded": (0, 75, -110, -80),
}
DRIVES = {
    "rigid": (RIGID, []),
    "compliant": (COMPLIANT, []),
    "mixed": MIXED,
}
LOADS = {"still": boomkit.Load(), "wind": boomkit.Load(wind_pressure=250, line_mass=30)}
FE_CASES = [(d, p, w) for d in DRIVES for p in POSES for w in LOADS]


def _fe_check(state, fe) -> None:
    miss = np.linalg.norm(state.deviation_vector - fe.displacement)
    assert miss < 2e-3 * np.linalg.norm(fe.displacement)
    for c in state.cylinders:
        assert c.force == pytest.approx(fe.cylinder_forces[c.joint], rel=2e-3)


@pytest.mark.parametrize(("drives", "pose", "load"), FE_CASES)
def test_linear_theory_matches_the_linear_fe(tmp_path, drives, pose, load):
    """Booms 1000× stiffer (drives too): within 0.2 % of the linear FE, deviation and forces."""
    cylinders, compliances = DRIVES[drives]
    boom = _load(tmp_path, cylinders=cylinders, compliances=compliances, scale=1000.0)
    q = np.radians(POSES[pose])
    state = boom.pose(q, load=LOADS[load])
    fe = fe_opensees.opensees_solve(boom, q, LOADS[load], ELEMENTS)
    _fe_check(state, fe)


@pytest.mark.parametrize(("drives", "pose", "load"), FE_CASES)
def test_second_order_matches_the_corotational_fe(tmp_path, drives, pose, load):
    """Real stiffness: within 0.2 % of the corotational FE, deviation and cylinder forces."""
    cylinders, compliances = DRIVES[drives]
    boom = _load(tmp_path, cylinders=cylinders, compliances=compliances)
    q = np.radians(POSES[pose])
    state = boom.pose(q, load=LOADS[load], theory="second-order")
    fe = fe_opensees.opensees_solve(boom, q, LOADS[load], ELEMENTS, corotational=True)
    _fe_check(state, fe)


def test_the_drives_matter_in_the_fe(tmp_path):
    """The FE tells the drives apart: moment-driven, rigid and compliant cylinders differ."""
    q = np.radians(POSES["raised"])
    out = []
    for cylinders in ((), RIGID, COMPLIANT):
        boom = _load(tmp_path, cylinders=cylinders)
        out.append(fe_opensees.opensees_solve(boom, q, None, ELEMENTS).displacement)
    assert np.linalg.norm(out[1] - out[0]) > 0.01 * np.linalg.norm(out[0])
    assert np.linalg.norm(out[2] - out[1]) > 0.1 * np.linalg.norm(out[1])


# -- make-urdf -------------------------------------------------------------------------
SPEC = """
name = "driven"
[slew]
turret_mass = 1000
{height}
[[section]]
name = "boom1"
length = 8.0
range_deg = [-5, 90]
material = {{ E = 2.06e11, equivalent_density = 9000 }}
box = {{ height = 0.8, width = 0.5, web = 0.008, flange = 0.012 }}
cylinder = {{ base = [0.9, -1.3], rod = [2.2, -0.45] }}
[[section]]
name = "boom2"
length = 7.0
fold = "R"
material = {{ E = 2.06e11, equivalent_density = 9000 }}
box = {{ height = 0.6, width = 0.4, web = 0.006, flange = 0.010 }}
cylinder = {{ base = [6.0, 0.5], rod = [-0.5, 0.45], stiffness = 4e7 }}
"""


def test_make_urdf_writes_the_cylinders_and_the_pivot_height(tmp_path):
    """Each section's cylinder in its links' frames; the pivot H above the ground frame."""
    from boomkit.generator import read_spec, write_urdf

    booms = []
    for height in ("", "height = 2.5"):
        spec = tmp_path / "s.toml"
        spec.write_text(SPEC.format(height=height))
        booms.append(write_urdf(read_spec(spec), tmp_path / f"b{len(booms)}.urdf"))
    low, high = booms
    j1, j2 = high.boom_model.cylinders
    ids = {n: high.model.getJointId(n) for n in ("slew", "j1", "j2")}
    assert (j1.joint, j1.joint_id, j1.parent_joint) == ("j1", ids["j1"], ids["slew"])
    assert np.allclose(j1.parent_point, [0.9, 0, -1.3]) and np.allclose(
        j1.child_point, [2.2, 0, -0.45]
    )
    assert j1.stiffness == np.inf
    assert (j2.joint_id, j2.parent_joint, j2.stiffness) == (ids["j2"], ids["j1"], 4e7)
    assert np.allclose(j2.parent_point, [6.0, 0, 0.5]) and np.allclose(
        j2.child_point, [-0.5, 0, 0.45]
    )
    q = np.radians([20.0, 30.0, -40.0])
    a, b = low.pose(q), high.pose(q)
    assert np.allclose(b.endpoint_rigid - a.endpoint_rigid, [0, 0, 2.5], atol=1e-12)
    assert np.allclose(b.deviation_vector, a.deviation_vector, atol=1e-12)
    assert [c.force for c in b.cylinders] == pytest.approx([c.force for c in a.cylinders])
    assert b.oMi_rigid[ids["j1"]][2, 3] == pytest.approx(2.5)


def test_pose_lists_the_cylinders_and_compliances(tmp_path, capsys):
    """`pose --json` lists each cylinder (SI) and compliant joint; the table shows them."""
    import json

    from checks import run_cli

    cylinders, compliances = MIXED
    path = tmp_path / "b.urdf"
    path.write_text(boom_urdf(cylinders=cylinders, compliances=compliances))
    q = ("0", "40", "-60", "-30")
    code, out, _ = run_cli(capsys, "pose", str(path), "--q", *q, "--json")
    assert code == 0
    data = json.loads(out)
    state = boomkit.load(path).pose(np.radians([float(v) for v in q]))
    assert [c["joint"] for c in data["cylinders"]] == ["j1", "j2"]
    for got, want in zip(data["cylinders"], state.cylinders, strict=True):
        assert set(got) == {"joint", "force", "length", "stroke_change", "joint_turn"}
        assert got["force"] == pytest.approx(want.force, rel=1e-12)
        assert got["stroke_change"] == pytest.approx(want.stroke_change, rel=1e-12)
    assert data["compliances"][0]["joint"] == "j3"
    assert data["compliances"][0]["joint_turn"] == pytest.approx(
        state.compliances[0].joint_turn, rel=1e-12
    )
    # The joint torques stay RNEA's.
    assert data["static_torque"] == pytest.approx(state.static_torque.tolist())
    code, out, _ = run_cli(capsys, "pose", str(path), "--q", *q)
    assert code == 0 and "cylinder" in out and "compliant joint" in out
    assert f"{state.cylinders[1].force / 1000:.3f}" in out


def test_a_compliant_prismatic_joint_gives_by_force_over_k(write_urdf):
    """A vertical slide with k [N/m]: the boom above it sinks rigidly by its force / k."""
    body = """
  <link name="base"/>
  <joint name="lift" type="prismatic"><parent link="base"/><child link="carriage"/>
    <origin xyz="0 0 0"/><axis xyz="0 0 1"/>
    <limit lower="0" upper="2" effort="1" velocity="1"/></joint>
  <link name="carriage"><inertial><origin xyz="0 0 0"/><mass value="300"/>
    <inertia ixx="1" ixy="0" ixz="0" iyy="1" iyz="0" izz="1"/></inertial></link>
  <joint name="j1" type="revolute"><parent link="carriage"/><child link="arm"/>
    <origin xyz="0 0 0.5"/><axis xyz="0 -1 0"/>
    <limit lower="-1.5" upper="1.5" effort="1" velocity="1"/></joint>
  <link name="arm"><beam EI="5e7"/>
    <inertial><origin xyz="3 0 0"/><mass value="200"/>
      <inertia ixx="1" ixy="0" ixz="0" iyy="1" iyz="0" izz="1"/></inertial></link>
  <joint name="tip_joint" type="fixed"><parent link="arm"/><child link="tip"/>
    <origin xyz="6 0 0"/></joint>
  <link name="tip"/>
"""
    q = np.array([1.0, 0.4])
    plain = boomkit.load(write_urdf(body, "plain.urdf")).pose(q)
    k = 2.0e6
    soft = body + f'<compliance joint="lift" k="{k}"/>'
    state = boomkit.load(write_urdf(soft, "soft.urdf")).pose(q)
    force = state.static_torque[0]
    assert force == pytest.approx(500 * G, rel=1e-12)  # it holds the whole boom
    assert state.compliances[0].joint_turn == pytest.approx(-force / k, rel=1e-12)
    shift = state.endpoint_deflected - plain.endpoint_deflected
    assert np.allclose(shift, [0.0, 0.0, -force / k], rtol=0, atol=1e-12)


def test_make_urdf_writes_a_joint_stiffness_as_a_compliance(tmp_path):
    """`joint_stiffness = k` writes a <compliance>; beside a cylinder or implausible: refused."""
    from boomkit.errors import SpecError
    from boomkit.generator import read_spec, write_urdf

    base = SPEC.format(height="")
    spec = tmp_path / "s.toml"
    # The second section's cylinder replaced by the stiffness of a linkage-driven joint.
    text = base.replace('name = "boom2"', 'name = "boom2"\njoint_stiffness = 3.0e7', 1)
    lines = [ln for ln in text.splitlines() if not ln.startswith("cylinder") or "6.0" not in ln]
    spec.write_text("\n".join(lines) + "\n")
    boom = write_urdf(read_spec(spec), tmp_path / "b.urdf")
    (comp,) = boom.boom_model.compliances
    assert (comp.joint, comp.k) == ("j2", 3.0e7)
    q = np.radians([0.0, 30.0, -40.0])
    state = boom.pose(q)
    (joint,) = state.compliances
    assert joint.joint_turn == pytest.approx(-state.static_torque[2] / 3.0e7, rel=1e-12)
    spec.write_text(base.replace('name = "boom2"', 'name = "boom2"\njoint_stiffness = 3.0e7', 1))
    with pytest.raises(SpecError, match="not beside it"):
        read_spec(spec)
    spec.write_text("\n".join(lines).replace("3.0e7", "3.0e16") + "\n")
    with pytest.raises(SpecError, match="joint stiffness 3e\\+16 N·m/rad is beyond"):
        read_spec(spec)


#: j2's dead centre (rigid): its rod end, the joint and its base on one line, the base
#: beyond the joint (the joint's rod angle turned onto the base's, less half a turn).
_BASE_J2 = np.array(CYLINDERS[1][1])[[0, 2]] - np.array([SECTIONS[0][1], 0.0])
_ROD_J2 = np.array(CYLINDERS[1][2])[[0, 2]]
DEAD_J2 = float(np.arctan2(_BASE_J2[1], _BASE_J2[0]) - np.arctan2(_ROD_J2[1], _ROD_J2[0]) - np.pi)


def _through_dead_centre(tmp_path: Path) -> boomkit.Boom:
    """The rigid-cylinder boom with j2's range down to −172°, past its dead centre."""
    assert -2.8 < DEAD_J2 < -2.2  # near −152°
    text = boom_urdf(cylinders=RIGID)
    old = '<limit lower="-2.2" upper="0.0" effort="1" velocity="1"/></joint>'
    assert text.count(old) == 2
    path = tmp_path / "dead.urdf"
    path.write_text(text.replace(old, old.replace("-2.2", "-3.0"), 1))
    return boomkit.load(path)


def _dead_poses() -> np.ndarray:
    """Poses over j2's range, thick about its dead centre (some at it, most not)."""
    # Before it, the links bent by the cylinder's force move its ends out of its reach;
    # at it, no lever arm; beyond it, the force falls off as the lever arm grows.
    near = DEAD_J2 + np.array([-0.1, -0.05, -0.01, -1e-3, 0.0, 1e-3, 0.05, 0.3])
    q2 = np.concatenate([np.linspace(-3.0, 0.0, 8), near])
    return np.column_stack([np.zeros_like(q2), np.full_like(q2, 0.6), q2, np.full_like(q2, -0.3)])


def _single(boom: boomkit.Boom, q: np.ndarray, theory: str) -> boomkit.PoseState | None:
    """The pose alone, or ``None`` where it is refused for its cylinder (naming j2)."""
    try:
        return boom.pose(q, theory=theory)
    except boomkit.LoadError as exc:
        assert "the cylinder of joint 'j2'" in str(exc) and "at pose 0" in str(exc), exc
        return None


@pytest.mark.parametrize("theory", ["linear", "second-order"])
def test_a_study_through_dead_centre_refuses_those_poses_only(tmp_path, theory):
    """One pose at dead centre no longer fails the batch: it is flagged, the rest as alone."""
    boom = _through_dead_centre(tmp_path)
    q = _dead_poses()
    arrays, comps = boom.study(q, methods=("paper",), theory=theory)
    singles = [_single(boom, qi, theory) for qi in q]
    refused = np.array([s is None for s in singles])
    assert np.array_equal(arrays.refused, refused)
    assert 0 < refused.sum() < 6 and refused[12] and not refused[:8].any()  # at it, not away
    # Placeholders, finite; the engine's own flags agree.
    assert np.isfinite(arrays.endpoint_deflected).all() and np.isfinite(comps["paper"].dq).all()
    state = boom.engine(boomkit.Load(), theory=theory).evaluate(q)
    assert np.array_equal(state.dead_centre, refused) and state.implausible()[refused].all()
    for i, one in enumerate(singles):
        if one is None:
            continue
        assert np.allclose(arrays.endpoint_deflected[i], one.endpoint_deflected, rtol=0, atol=1e-9)
        assert np.allclose(arrays.static_torque[i], one.static_torque, rtol=1e-9, atol=1e-6)
        paper = compensate(boom, q[i], "paper", theory=theory)
        assert np.allclose(comps["paper"].dq[i], paper.dq, rtol=0, atol=1e-9)


def test_both_refusals_name_the_joint_and_the_pose(tmp_path):
    """At dead centre, and just beside it where the oil cannot give that far: two reasons."""
    boom = _through_dead_centre(tmp_path)
    q = _dead_poses()
    state = boom.engine(boomkit.Load()).evaluate(q)
    codes = state.cylinder_refusal[:, 1]
    assert codes[12] == 1 and (codes == 2).any()  # no lever arm; out of reach
    assert not state.cylinder_refusal[:, [0, 2]].any()
    lever = np.abs(state.cylinder_lever[:, 1])
    length = boom.engine(boomkit.Load()).evaluate(q).cylinder_length[:, 1]
    # Dead centre exactly where the lever arm is below a thousandth of the length.
    assert np.array_equal(codes == 1, lever < 1e-3 * (length - state.stroke_change[:, 1]))
    for i in np.flatnonzero(codes == 2):
        with pytest.raises(boomkit.LoadError, match="'j2' cannot shorten to .* at pose 0"):
            boom.pose(q[i])
    with pytest.raises(boomkit.LoadError, match="'j2' points through its joint at pose 0"):
        compensate(boom, q[12], "exact")
    # Reach from there: refused before the search, in one line.
    target = boom.pose(q[0]).endpoint_rigid
    with pytest.raises(boomkit.LoadError, match="'j2' points through its joint at pose 0"):
        boom.reach(target, q_from=q[12])


def test_cli_study_through_dead_centre_counts_the_refused_rows(tmp_path, capsys):
    """`boomkit study` writes the other rows, as poses alone give them, and says how many."""
    import json

    from boomkit.cli import main

    boom = _through_dead_centre(tmp_path)
    q = _dead_poses()
    grid = ",".join(
        f"{name}={'|'.join(repr(float(v)) for v in np.unique(np.degrees(q[:, k])))}"
        for k, name in enumerate(boom.joint_names)
    )
    out = tmp_path / "rows.csv"
    path = str(tmp_path / "dead.urdf")
    assert main(["study", path, "--grid", grid, "-o", str(out), "--json-summary"]) == 0
    printed, err = capsys.readouterr()
    rows = np.genfromtxt(out, delimiter=",", names=True)
    poses = np.radians(np.column_stack([rows[f"q{k}_deg"] for k in range(4)]))
    refused = [i for i, qi in enumerate(q) if _single(boom, qi, "linear") is None]
    assert len(refused) and poses.shape[0] == q.shape[0] - len(refused)
    assert f"; {len(refused)} pose(s) with a cylinder at dead centre" in err
    summary = json.loads(printed)
    assert summary["refused_dead_centre"] == len(refused) and summary["rows"] == poses.shape[0]
    for row, qi in zip(rows, poses, strict=True):
        # The pose as given (the CSV's degrees are rounded), its deviation as written.
        (i,) = np.flatnonzero(np.abs(q - qi).max(axis=1) < 1e-9)
        assert i not in refused
        one = boom.pose(q[i])
        assert row["deviation_m"] == pytest.approx(one.deviation, rel=1e-9, abs=1e-12)
    code = main(["pose", path, "--q", *(repr(float(v)) for v in np.degrees(q[12]))])
    out_text, err = capsys.readouterr()
    assert code == 2 and out_text == "" and err.count("\n") == 1, err
    assert "the cylinder of joint 'j2' points through its joint at pose 0" in err


def test_worst_does_not_climb_into_dead_centre(tmp_path, monkeypatch):
    """The search over a range through dead centre finds a pose the cylinder holds.

    It meets poses at dead centre on its way (the deviation grows towards it) and
    passes them over.
    """
    from boomkit.deflection import Engine

    boom = _through_dead_centre(tmp_path)
    met = []
    evaluate = Engine.evaluate

    def counted(self, q, *args, **kwargs):
        state = evaluate(self, q, *args, **kwargs)
        met.append(int(state.dead_centre.sum()))
        return state

    monkeypatch.setattr(Engine, "evaluate", counted)
    worst = boom.worst("deviation", samples=256, starts=4)
    monkeypatch.undo()
    assert sum(met) > 0
    one = boom.pose(worst.q)  # held: no LoadError
    assert worst.value == pytest.approx(one.deviation, rel=1e-9)
    # No sampled pose the cylinder holds deviates more.
    rng = np.random.default_rng(19)
    q = boom.lower + rng.uniform(size=(2000, 4)) * (boom.upper - boom.lower)
    state = boom.engine(boomkit.Load()).evaluate(q)
    held = ~state.dead_centre
    assert state.deviation[held].max() <= worst.value * (1 + 1e-9)


@pytest.mark.parametrize("theory", ["linear", "second-order"])
def test_an_evaluation_through_dead_centre_is_judged_as_its_state(tmp_path, theory):
    """Engine.implausible of an evaluation flags the dead-centre poses its state does."""
    boom = _through_dead_centre(tmp_path)
    engine = boom.engine(boomkit.Load(), theory=theory)
    ev = engine.evaluation(_dead_poses())
    want = engine.batch_state(ev, False).implausible()
    assert want.any() and not want.all()
    assert np.array_equal(engine.implausible(ev), want)


@pytest.mark.parametrize("theory", ["linear", "second-order"])
def test_unheld_poses_are_where_the_report_has_a_code(tmp_path, theory):
    """Drives.unheld: a pose whose report codes are not all HELD, dead centre and reach alike."""
    from boomkit.drives import HELD

    boom = _through_dead_centre(tmp_path)
    engine = boom.engine(boomkit.Load(), theory=theory)
    ev = engine.evaluation(_dead_poses())
    codes = engine.drive.report(ev)[5]
    assert (codes == HELD).any() and (codes != HELD).any()
    np.testing.assert_array_equal(engine.drive.unheld(ev), (codes != HELD).any(axis=1))


def test_the_unheld_kernel_refuses_flags_of_other_sizes():
    """Flags that do not fit: a ValueError naming them, no crash."""
    from boomkit import _drives

    with pytest.raises(ValueError, match="dead"):
        _drives.unheld(np.zeros(5, dtype=bool), [None, None], np.empty(2, dtype=bool))
    with pytest.raises(ValueError, match="lost"):
        _drives.unheld(np.zeros((2, 2), dtype=bool), [None], np.empty(2, dtype=bool))
    with pytest.raises(ValueError, match="lost"):
        lost = [np.zeros(3, dtype=bool), None]
        _drives.unheld(np.zeros((2, 2), dtype=bool), lost, np.empty(2, dtype=bool))
    with pytest.raises(TypeError, match="out"):
        _drives.unheld(np.zeros((2, 2), dtype=bool), [None, None], np.empty(2))
