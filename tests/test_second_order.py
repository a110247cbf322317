"""Second-order statics against a geometrically non-linear (corotational) OpenSees frame."""

from __future__ import annotations

import numpy as np
import pytest
from checks import run_cli
from conftest import ROOT

import boomkit
from boomkit.compensation import compensate

fe_opensees = pytest.importorskip(
    "fe_opensees", reason="OpenSeesPy needs Debian's libblas3 and liblapack3"
)

#: 16 elements per link in 10 Newton load steps, as the issue's reference model.
ELEMENTS = 16

CONCRETE = 29.5  # [kg/m], 2400 kg/m³ in a 125 mm bore

#: (boom, joint angles [deg], load): extended, raised and folded poses, light and heavy.
CASES = [
    ("boom_24m_3r", (0, 5, -5, 35), boomkit.Load(density=7000)),
    ("boom_24m_3r", (0, 53, -5, 35), boomkit.Load(density=7000)),
    ("boom_24m_3r", (0, 37, -5, 35), boomkit.Load(density=19646)),
    ("boom_24m_3r", (0, 53, -5, 35), boomkit.Load(density=19646)),
    ("boom_24m_3r", (0, 53, -73, -49), boomkit.Load(density=19646)),
    ("boom_24m_3r", (0, 20, -30, 10), boomkit.Load(density=7000, payload=300)),
    ("boom_36m_4r", (0, 10, -10, -5, 20), boomkit.Load(line_mass=CONCRETE)),
    ("boom_36m_4r", (0, 60, -40, -30, -20), boomkit.Load(line_mass=CONCRETE, payload=200)),
    ("boom_36m_4r", (0, 80, -120, -90, -60), boomkit.Load()),
    ("boom_52m_5rz", (0, 75, -30, -20, -10, -10), boomkit.Load()),
    ("boom_52m_5rz", (0, 75, -30, -20, -10, -10), boomkit.Load(line_mass=CONCRETE)),
    ("boom_52m_5rz", (0, 5, -5, 5, -5, 5), boomkit.Load(wind_pressure=250)),
]


def _boom(name: str) -> boomkit.Boom:
    return boomkit.load(ROOT / "urdf" / f"{name}.urdf")


@pytest.mark.parametrize(("name", "q_deg", "load"), CASES)
def test_second_order_deviation_matches_corotational_fe(name, q_deg, load):
    """The deviation vector is within 0.1 % of the corotational FE's, or 0.2 mm."""
    boom = _boom(name)
    q = np.radians(q_deg)
    state = boom.pose(q, load=load, theory="second-order")
    fe = fe_opensees.opensees_endpoint_displacement(boom, q, load, ELEMENTS, corotational=True)
    assert state.theory == "second-order" and state.iterations >= 2
    miss = np.linalg.norm(state.deviation_vector - fe)
    assert miss < max(1e-3 * np.linalg.norm(fe), 2e-4)


def test_linear_theory_is_what_the_corotational_fe_shows_it_to_be():
    """First order under-predicts the heavy raised boom by millimetres; second order does not."""
    boom = _boom("boom_24m_3r")
    q, load = np.radians((0, 37, -5, 35)), boomkit.Load(density=19646)
    fe = fe_opensees.opensees_endpoint_displacement(boom, q, load, ELEMENTS, corotational=True)
    linear = boom.pose(q, load=load).deviation_vector
    second = boom.pose(q, load=load, theory="second-order").deviation_vector
    assert np.linalg.norm(linear - fe) > 5e-3
    assert np.linalg.norm(second - fe) < 1e-4
    assert np.linalg.norm(second) > np.linalg.norm(linear)  # the raised boom bends more


@pytest.mark.parametrize(
    ("name", "q_deg", "load"),
    [
        ("boom_24m_3r", (0, 37, -5, 35), boomkit.Load(density=19646)),
        ("boom_24m_3r", (0, 5, -5, 35), boomkit.Load(density=7000)),
        ("boom_52m_5rz", (0, 75, -30, -20, -10, -10), boomkit.Load(line_mass=CONCRETE)),
    ],
)
def test_second_order_exact_compensation_lands_on_target_in_the_fe(name, q_deg, load):
    """The corotational FE at the commanded angles puts the endpoint within 0.3 mm of target."""
    boom = _boom(name)
    q = np.radians(q_deg)
    comp = compensate(boom, q, "exact", load=load, theory="second-order")
    assert comp.theory == "second-order" and comp.residual < 1e-6
    fe = fe_opensees.opensees_endpoint_displacement(
        boom, comp.q_command, load, ELEMENTS, corotational=True
    )
    rigid = boom.pose(comp.q_command, load=load).endpoint_rigid
    assert np.linalg.norm(rigid + fe - comp.endpoint_target) < 3e-4


def test_second_order_study_equals_the_single_pose():
    """The vectorised second-order engine gives Boom.pose's second-order numbers."""
    boom = _boom("boom_36m_4r")
    rng = np.random.default_rng(61)
    q = rng.uniform(np.maximum(boom.lower, -np.pi), np.minimum(boom.upper, np.pi), (8, 5))
    load = boomkit.Load(line_mass=CONCRETE, wind_pressure=100)
    arrays, _ = boom.study(q, load=load, methods=(), theory="second-order")
    for k, qk in enumerate(q):
        ref = boom.pose(qk, load=load, theory="second-order")
        np.testing.assert_allclose(arrays.endpoint_deflected[k], ref.endpoint_deflected, atol=1e-9)


def test_a_boom_too_soft_for_second_order_is_refused(write_urdf, cantilever_urdf):
    """Past buckling the iteration diverges and the pose is refused with a clear message."""
    # A column 4° off vertical under a tip mass of 1.6 times its Euler load π²EI/4L²
    # (6.2 kN): linear statics give a plausible 0.19 m of sway, second order has none.
    body = cantilever_urdf(beam='EI="1e4"', mass=1.0, length=2.0)
    body += """
  <joint name="hang" type="fixed"><parent link="tip"/><child link="weight"/></joint>
  <link name="weight"><inertial><mass value="1000"/>
    <inertia ixx="1" ixy="0" ixz="0" iyy="1" iyz="0" izz="1"/></inertial></link>
"""
    boom = boomkit.load(write_urdf(body))
    assert 0.1 < boom.pose([1.5]).deviation < 0.3
    with pytest.raises(boomkit.BoomkitError, match="past buckling.*'arm', carries 1.59 times"):
        boom.pose([1.5], theory="second-order")
    # Exactly upright it has no sideways load to excite the buckling, and is refused alike.
    with pytest.raises(boomkit.BoomkitError, match="past buckling.*'arm', carries 1.59 times"):
        boom.pose([np.pi / 2], theory="second-order", allow_outside_limits=True)


def test_unknown_theory_is_refused(boom):
    """An unknown theory names the valid ones."""
    with pytest.raises(boomkit.BoomkitError, match="linear or second-order"):
        boom.pose(np.zeros(4), theory="third-order")


# -- a single link under high axial compression (issue 19, item 5) -------------------------

COLUMN_EI, COLUMN_L = 1e6, 4.0  # [N·m²], [m]
#: The Euler load of a tip-loaded cantilever, π²EI/4L² [N], and the critical total weight
#: of a uniform cantilever column under its own weight, 7.837 EI/L² [N].
EULER = np.pi**2 * COLUMN_EI / (4.0 * COLUMN_L**2)
SELF_WEIGHT_CRITICAL = 7.837 * COLUMN_EI / COLUMN_L**2
#: The small lateral load that makes the column bend: this fraction of its axial load,
#: at the tip (the column is upright). At 1e-4 the tip turns under 2.5 mrad up to 0.95 of
#: the Euler load; at 1e-3 (25 mrad there) the terms beyond second order, amplified as the
#: beam-column effect is, put second order 0.17 % from the FE.
LATERAL = 1e-4


def _column(write_urdf, mass: float) -> boomkit.Boom:
    """An upright link (the joint at π/2) of EI 1e6 N·m² and 4 m, of ``mass`` [kg]."""
    body = f"""
  <link name="base"/>
  <joint name="j" type="revolute"><parent link="base"/><child link="arm"/>
    <origin xyz="0 0 0"/><axis xyz="0 -1 0"/>
    <limit lower="-1.6" upper="1.6" effort="1" velocity="1"/></joint>
  <link name="arm"><inertial><origin xyz="{COLUMN_L / 2} 0 0"/><mass value="{mass}"/>
      <inertia ixx="1" ixy="0" ixz="0" iyy="1" iyz="0" izz="1"/></inertial>
    <beam EI="{COLUMN_EI}"/></link>
  <joint name="tip_joint" type="fixed"><parent link="arm"/><child link="tip"/>
    <origin xyz="{COLUMN_L} 0 0"/></joint>
  <link name="tip"/>
"""
    return boomkit.load(write_urdf(body))


def _compressed(write_urdf, kind: str, ratio: float, lateral: float = LATERAL):
    """The upright column at ``ratio`` of its critical load, tip-loaded or by its weight."""
    if kind == "tip":
        boom = _column(write_urdf, 1e-3)
        g = float(np.linalg.norm(boom.engine().case.gravity))
        P = ratio * EULER
        return boom, boomkit.Load(payload=P / g, tip_force=(lateral * P, 0.0, 0.0))
    boom = _column(write_urdf, 1.0)
    g = float(np.linalg.norm(boom.engine().case.gravity))
    W = ratio * SELF_WEIGHT_CRITICAL
    boom = _column(write_urdf, W / g)
    return boom, boomkit.Load(tip_force=(lateral * W, 0.0, 0.0))


UPRIGHT = np.array([np.pi / 2])


def _converged_fe(boom, load):
    """The corotational FE's endpoint displacement, and the relative error of its 128 elements.

    Richardson-extrapolated from 64 and 128 elements (its error falls as the square of
    the element's length).
    """
    fe = [
        fe_opensees.opensees_endpoint_displacement(
            boom, UPRIGHT, load, elements, corotational=True, steps=20
        )
        for elements in (64, 128)
    ]
    ref = fe[1] + (fe[1] - fe[0]) / 3.0
    return ref, np.linalg.norm(fe[1] - ref) / np.linalg.norm(ref)


@pytest.mark.parametrize("kind", ["tip", "weight"])
@pytest.mark.parametrize("ratio", [0.7, 0.8, 0.9, 0.95])
def test_a_compressed_column_matches_the_corotational_fe(write_urdf, kind, ratio):
    """Up to 0.95 of the buckling load: accepted, within 0.1 % of the converged FE."""
    boom, load = _compressed(write_urdf, kind, ratio)
    state = boom.pose(UPRIGHT, load=load, theory="second-order", allow_outside_limits=True)
    fe, fe_error = _converged_fe(boom, load)
    # The FE is itself converged (128 elements within 0.03 % of the extrapolation; 16
    # would be 4 % off at 0.95 of the Euler load).
    assert fe_error < 3e-4
    assert np.linalg.norm(state.deviation_vector - fe) < 1e-3 * np.linalg.norm(fe)
    # Not a plain iteration's hundreds of steps (Anderson's: 4 to 7 here).
    assert 2 <= state.iterations <= 12


@pytest.mark.parametrize("ratio", [0.1, 0.5, 0.7, 0.9, 0.95, 0.99])
def test_a_tip_loaded_column_bends_as_the_beam_column_closed_form(write_urdf, ratio):
    """δ = H (tan kL − kL)/(k P), k² = P/EI: exact integration, converged near buckling too."""
    boom, load = _compressed(write_urdf, "tip", ratio)
    state = boom.pose(UPRIGHT, load=load, theory="second-order", allow_outside_limits=True)
    P = ratio * EULER
    k = np.sqrt(P / COLUMN_EI)
    exact = LATERAL * P * (np.tan(k * COLUMN_L) - k * COLUMN_L) / (k * P)
    # The tolerance bounds what is left of the error (1e-7 m), not the last step alone.
    assert abs(state.deviation_vector[0] - exact) < max(1.5e-4 * exact, 1e-7)


@pytest.mark.parametrize("kind", ["tip", "weight"])
def test_a_column_past_buckling_is_refused(write_urdf, kind):
    """At 1.05 of its critical load a column is refused, bent or exactly upright."""
    boom, load = _compressed(write_urdf, kind, 1.05)
    message = r"^pose 0 is past buckling: .* grows 1.0\d-fold .*'arm', carries 1.05 times"
    with pytest.raises(boomkit.BoomkitError, match=message):
        boom.pose(UPRIGHT, load=load, theory="second-order", allow_outside_limits=True)
    boom, load = _compressed(write_urdf, kind, 1.05, lateral=0.0)
    with pytest.raises(boomkit.BoomkitError, match=message):
        boom.pose(UPRIGHT, load=load, theory="second-order", allow_outside_limits=True)
    # Exactly upright at 0.95 it stands, straight.
    boom, load = _compressed(write_urdf, kind, 0.95, lateral=0.0)
    state = boom.pose(UPRIGHT, load=load, theory="second-order", allow_outside_limits=True)
    assert state.deviation < 1e-9


def _buckling_outcome(boom, load, q):
    """The first pose refused as past buckling in a batch (``None``: all stand)."""
    try:
        boom.engine(load, theory="second-order").evaluate(q)
    except boomkit.BoomkitError as error:
        assert "past buckling" in str(error)
        return int(str(error).split()[1])
    return None


@pytest.mark.parametrize("kind", ["tip", "weight"])
@pytest.mark.parametrize("lateral", [LATERAL, 0.0])
def test_the_probe_mapped_along_the_iteration_refuses_what_the_probe_of_the_answer_does(
    write_urdf, monkeypatch, kind, lateral
):
    """Mapped with the iterates or after them from the answer: the same poses refused.

    Around the critical load (0.98 stands, 1.02 does not), upright and tilted (bent by
    its weight), in one batch with a hanging pose (in tension: never probed). Upright
    without a lateral load the iterate converges at its first map and is probed from its
    answer; bent, its disturbance rides along the iteration.
    """
    from boomkit.theories.second_order import SecondOrder

    q = np.array([[-np.pi / 2], [np.pi / 2 - 0.01], [np.pi / 2], [np.pi / 2 - 0.002]])
    for ratio, refused in ((0.98, None), (1.02, 1)):
        boom, load = _compressed(write_urdf, kind, ratio, lateral)
        along = _buckling_outcome(boom, load, q)
        with monkeypatch.context() as patch:
            # No disturbance mapped along: every pose probed from its answer.
            patch.setattr(SecondOrder, "_disturbance", lambda *args: None)
            answer = _buckling_outcome(boom, load, q)
        assert along == answer == refused
        # Alone, the upright pose is judged alike; and in a batch too large to map its
        # disturbed states in the iterates' call (each pose five times over).
        assert _buckling_outcome(boom, load, q[2:3]) == (None if refused is None else 0)
        many = _buckling_outcome(boom, load, np.repeat(q, 5, axis=0))
        assert many == (None if refused is None else 5)


def test_the_batch_near_buckling_equals_the_single_pose(write_urdf):
    """Each pose iterates until it has converged: alone or in a batch, the same answer."""
    boom, load = _compressed(write_urdf, "tip", 0.9)
    q = np.radians([[90.0], [89.99], [89.95], [89.9], [89.8]])
    state = boom.engine(load, theory="second-order").evaluate(q)
    for k, qk in enumerate(q):
        one = boom.pose(qk, load=load, theory="second-order", allow_outside_limits=True)
        np.testing.assert_allclose(state.deviation_vector[k], one.deviation_vector, atol=1e-12)
        assert state.iterations[k] == one.iterations
    assert len(set(state.iterations.tolist())) > 1  # each pose its own count


def test_linear_theory_errs_by_about_the_euler_ratio(write_urdf):
    """At 0.1 of the Euler load linear statics are 9.9 % low against the corotational FE."""
    for kind in ("tip", "weight"):
        boom, load = _compressed(write_urdf, kind, 0.1)
        fe, _ = _converged_fe(boom, load)
        linear = boom.pose(UPRIGHT, load=load, allow_outside_limits=True).deviation_vector
        error = np.linalg.norm(linear - fe) / np.linalg.norm(fe)
        assert 0.09 < error < 0.11


def test_linear_theory_warns_of_a_compressed_link(write_urdf, capsys, tmp_path):
    """Beyond 0.1 of its Euler load: one line naming the link and the ratio; a study counts."""
    boom, load = _compressed(write_urdf, "tip", 0.12)
    state = boom.pose(UPRIGHT, load=load, allow_outside_limits=True)
    assert (
        "link 'arm' is compressed to 0.12 of its Euler load: linear statics miss its "
        "beam-column effect and err by about 12 % here (against a corotational FE); use "
        "--theory second-order"
    ) in state.warnings
    second = boom.pose(UPRIGHT, load=load, theory="second-order", allow_outside_limits=True)
    assert not any("Euler" in w for w in second.warnings)
    boom, load = _compressed(write_urdf, "tip", 0.08)
    assert not any(
        "Euler" in w for w in boom.pose(UPRIGHT, load=load, allow_outside_limits=True).warnings
    )
    # A study says it once, in its summary line, whatever the number of rows.
    boom, load = _compressed(write_urdf, "tip", 0.12)
    urdf = tmp_path / "robot.urdf"
    code, _, err = run_cli(
        capsys,
        "study",
        str(urdf),
        "--random",
        "50",
        "--seed",
        "1",
        "--payload",
        str(load.payload),
        "--method",
        "none",
        "-o",
        str(tmp_path / "s.csv"),
    )
    assert code == 0 and err.count("beyond the accuracy of linear statics") == 1


# -- the beam-column integration itself (pure numpy) ----------------------------------------


def _random_beam_column(seed: int):
    """A random slope polynomial, linear load, and point forces inboard and at the tip."""
    rng = np.random.default_rng(seed)
    n, L = 3, np.array([2.0, 5.0, 9.0])
    coef = rng.normal(size=(n, 8, 3)) * 1e-3
    coef[..., 0] = 0.0  # the slope has no axial part
    q0, q1 = rng.normal(size=(n, 3)) * 1e3, rng.normal(size=(n, 3)) * 1e3
    forces = rng.normal(size=(n, 3, 3)) * 1e4
    positions = L[:, None] * np.array([0.3, 0.71, 1.0])
    return L, coef, q0, q1, forces, positions


def test_the_beam_column_moment_is_the_integral_of_the_slope_times_the_outboard_load():
    """ΔM(x) = ∫ₓᴸ u′ × V dξ by Gauss quadrature between the point loads (independent)."""
    from boomkit.theories.beam_column import beam_column_moment

    L, coef, q0, q1, forces, positions = _random_beam_column(3)
    x = L[:, None] * np.linspace(0.0, 1.0, 23)
    got = beam_column_moment(L, coef, q0, q1, forces, positions, x)
    t, w = np.polynomial.legendre.leggauss(30)
    for i in range(L.size):
        for s, xs in enumerate(x[i]):
            cuts = sorted({xs, *(a for a in positions[i] if a > xs), L[i]})
            total = np.zeros(3)
            for a, b in zip(cuts[:-1], cuts[1:], strict=True):
                xi = (a + b) / 2 + (b - a) / 2 * t
                f = xi / L[i]
                slope = np.polynomial.polynomial.polyval(f, coef[i]).T  # (m, 3)
                V = (
                    q0[i] * (L[i] - xi)[:, None]
                    + (q1[i] - q0[i]) * ((L[i] ** 2 - xi**2) / (2 * L[i]))[:, None]
                    + sum(
                        F * (xi < p)[:, None] for F, p in zip(forces[i], positions[i], strict=True)
                    )
                )
                total += (b - a) / 2 * (w[:, None] * np.cross(slope, V)).sum(axis=0)
            np.testing.assert_allclose(got[i, s], total, rtol=1e-10, atol=1e-9)


def test_the_beam_column_response_integrates_its_moment_twice():
    """Rotation′ = ΔM/K and deflection′ = the slope, from a clamped root (finite differences)."""
    from boomkit.beam import BeamStiffness
    from boomkit.theories.beam_column import basis, beam_column_moment, beam_column_response

    L, coef, q0, q1, forces, positions = _random_beam_column(5)
    stiffness = BeamStiffness(EI=3e6, EI_lateral=5e6, GJ=2e6)
    h = 1e-5
    f = np.concatenate([[0.0], np.linspace(0.04, 0.94, 19)])  # none at a point load (a kink)
    x = L[:, None] * np.concatenate([f, f - h, f + h])[None]
    alpha = positions / L[:, None]
    disp, rot = beam_column_response(
        stiffness, L, coef, q0, q1, forces, basis(x / L[:, None], alpha)
    )
    # One layout for all poses gives the same as a layout per pose.
    same = beam_column_response(stiffness, L, coef, q0, q1, forces[:, :2], basis(f, alpha[0, :2]))
    check = beam_column_response(
        stiffness, L, coef, q0, q1, forces[:, :2], basis(np.tile(f, (3, 1)), alpha[:, :2])
    )
    np.testing.assert_allclose(same[0], check[0], rtol=1e-12, atol=1e-18)
    m = f.size
    assert np.all(disp[:, 0] == 0.0) and np.all(rot[:, 0] == 0.0)
    dx = (2 * h * L)[:, None]
    d_rot = (rot[:, 2 * m :] - rot[:, m : 2 * m]) / dx[..., None]
    d_disp = (disp[:, 2 * m :] - disp[:, m : 2 * m]) / dx[..., None]
    moment = beam_column_moment(L, coef, q0, q1, forces, positions, x[:, :m])
    K = np.array([stiffness.GJ, stiffness.EI_lateral, stiffness.EI])
    np.testing.assert_allclose(d_rot[:, 1:], (moment / K)[:, 1:], rtol=1e-6, atol=1e-12)
    np.testing.assert_allclose(d_disp[:, 1:, 1], rot[:, 1:m, 2], rtol=1e-6, atol=1e-12)
    np.testing.assert_allclose(d_disp[:, 1:, 2], -rot[:, 1:m, 1], rtol=1e-6, atol=1e-12)


def _ramped(seed: int):
    """:func:`_random_beam_column` with ramp loads inboard and a tapered section."""
    from boomkit.sections import TaperedStiffness

    L, coef, q0, q1, forces, positions = _random_beam_column(seed)
    rng = np.random.default_rng(seed + 100)
    ramps = rng.normal(size=(L.size, 2, 3)) * 1e3
    ramp_positions = L[:, None] * np.array([0.2, 0.55])
    at = np.array([0.0, 0.4, 1.0])
    stiffness = TaperedStiffness(
        EI=2e6,
        EI_lateral=3e6,
        GJ=1e6,
        profiles={
            "EI": (at, np.array([4e6, 2.5e6, 1e6])),
            "EI_lateral": (at[[0, 2]], np.array([6e6, 1.5e6])),
            "GJ": (at, np.array([2e6, 1e6, 0.7e6])),
        },
    )
    return L, coef, q0, q1, forces, positions, ramps, ramp_positions, stiffness


def _outboard_by_hand(L, xi, q0, q1, forces, positions, ramps, ramp_positions):
    """V(ξ), the resultant of the loads beyond ξ, summed term by term (independent)."""
    V = q0 * (L - xi)[:, None] + (q1 - q0) * ((L**2 - xi**2) / (2 * L))[:, None]
    V = V + sum(F * (xi < p)[:, None] for F, p in zip(forces, positions, strict=True))
    for c, r in zip(ramps, ramp_positions, strict=True):
        V = V + c * (((L - r) ** 2 - (np.maximum(xi, r) - r) ** 2) / 2.0)[:, None]
    return V


def test_the_beam_column_moment_with_ramps_is_the_integral_of_the_slope_times_the_outboard_load():
    """ΔM(x) = ∫ₓᴸ u′ × V dξ, ramps in V, by Gauss quadrature between the breaks (independent)."""
    from boomkit.theories.beam_column import beam_column_moment

    L, coef, q0, q1, forces, positions, ramps, rpos, _ = _ramped(7)
    x = L[:, None] * np.linspace(0.0, 1.0, 23)
    got = beam_column_moment(L, coef, q0, q1, forces, positions, x, ramps, rpos)
    t, w = np.polynomial.legendre.leggauss(30)
    for i in range(L.size):
        for s, xs in enumerate(x[i]):
            cuts = sorted({xs, *(a for a in (*positions[i], *rpos[i]) if a > xs), L[i]})
            total = np.zeros(3)
            for a, b in zip(cuts[:-1], cuts[1:], strict=True):
                xi = (a + b) / 2 + (b - a) / 2 * t
                slope = np.polynomial.polynomial.polyval(xi / L[i], coef[i]).T  # (m, 3)
                V = _outboard_by_hand(
                    L[i], xi, q0[i], q1[i], forces[i], positions[i], ramps[i], rpos[i]
                )
                total += (b - a) / 2 * (w[:, None] * np.cross(slope, V)).sum(axis=0)
            np.testing.assert_allclose(got[i, s], total, rtol=1e-10, atol=1e-9)


def test_the_tapered_beam_column_response_is_the_double_integral_of_its_moment():
    """The rotation is ∫₀ˣ ΔM/K(ξ) dξ, the deflection ∫₀ˣ of it: by dense direct quadrature."""
    from boomkit.theories.beam_column import (
        beam_column_moment,
        beam_column_response,
        tapered_basis,
    )

    L, coef, q0, q1, forces, positions, ramps, rpos, stiffness = _ramped(11)
    f = np.array([0.0, 0.1, 0.3, 0.4, 0.5, 0.77, 1.0])
    alpha, rho = positions / L[:, None], rpos / L[:, None]
    where = tapered_basis(stiffness, f, alpha[0], rho[0])
    disp, rot = beam_column_response(stiffness, L, coef, q0, q1, forces, where, ramps)
    # A map per pose gives the same.
    per_pose = tapered_basis(stiffness, np.tile(f, (3, 1)), alpha, rho)
    again = beam_column_response(stiffness, L, coef, q0, q1, forces, per_pose, ramps)
    np.testing.assert_allclose(again[0], disp, rtol=1e-12, atol=1e-18)
    np.testing.assert_allclose(again[1], rot, rtol=1e-12, atol=1e-18)
    # Direct: 400 equal pieces of 6 Gauss points on [0, f], cut at the loads and stations.
    t, w = np.polynomial.legendre.leggauss(6)
    for i in range(L.size):
        for s, fs in enumerate(f[1:], start=1):
            breaks = np.concatenate([alpha[i], rho[i], [0.4]])
            edges = np.unique(np.concatenate([np.linspace(0.0, fs, 401), breaks[breaks < fs]]))
            lo, hi = edges[:-1, None], edges[1:, None]
            tt = (lo + (hi - lo) * (t + 1) / 2).reshape(-1)
            ww = ((hi - lo) / 2 * w).reshape(-1)
            moment = beam_column_moment(
                L[i : i + 1], coef[i : i + 1], q0[i : i + 1], q1[i : i + 1],
                forces[i : i + 1], positions[i : i + 1], L[i] * tt[None],
                ramps[i : i + 1], rpos[i : i + 1],
            )[0]  # fmt: skip
            K = np.stack(
                [np.interp(tt, *stiffness.profiles[k]) for k in ("GJ", "EI_lateral", "EI")], axis=1
            )
            rot_ref = L[i] * (ww[:, None] * moment / K).sum(axis=0)
            bend = L[i] ** 2 * ((ww * (fs - tt))[:, None] * moment / K).sum(axis=0)
            np.testing.assert_allclose(rot[i, s], rot_ref, rtol=1e-10, atol=1e-18)
            np.testing.assert_allclose(disp[i, s, 1:], [bend[2], -bend[1]], rtol=1e-10, atol=1e-18)
            assert disp[i, s, 0] == 0.0
    assert np.all(disp[:, 0] == 0.0) and np.all(rot[:, 0] == 0.0)


def test_the_tapered_map_of_a_uniform_section_is_the_closed_form():
    """With one stiffness and no ramps the quadrature gives the closed form's map over K."""
    from boomkit.beam import BeamStiffness
    from boomkit.theories.beam_column import basis, tapered_basis

    stiffness = BeamStiffness(EI=3e6, EI_lateral=5e6, GJ=2e6)
    f, alpha = np.array([0.0, 0.2, 0.6, 1.0]), np.array([0.3, 1.0])
    closed = basis(f, alpha)
    maps = tapered_basis(stiffness, f, alpha, np.zeros(0)).maps
    for c, K in enumerate((stiffness.GJ, stiffness.EI_lateral, stiffness.EI)):
        np.testing.assert_allclose(maps[c] * K, closed, rtol=1e-12, atol=1e-15)


# -- a tapered column: the beam-column moment integrated along the stations -----------------

#: EI from twice to once COLUMN_EI, root to tip (both bending planes); the area, whose
#: shape the own weight follows, from 2 to 1.2 at mid-span to 1 (a ramp load at 0.5).
TAPER_EI = (2.0 * COLUMN_EI, COLUMN_EI)
TAPER_A = ((0.0, 2.0), (0.5, 1.2), (1.0, 1.0))


def _area_centre() -> float:
    """The centre of the area's span [fraction], ∫ f A / ∫ A (piecewise linear, exact)."""
    total = moment = 0.0
    for (f0, a), (f1, b) in zip(TAPER_A[:-1], TAPER_A[1:], strict=True):
        total += (a + b) / 2.0 * (f1 - f0)
        moment += (f1 - f0) * (a * (2.0 * f0 + f1) + b * (f0 + 2.0 * f1)) / 6.0
    return moment / total


def _tapered_column(write_urdf, mass: float) -> boomkit.Boom:
    """The upright column of :func:`_column`, tapered by stations.

    Its centre of mass is the area's: all its own weight follows A(x).
    """
    (e0, e1), mid = TAPER_EI, TAPER_A[1]
    stations = (
        f'<station at="0" EI="{e0}" EI_lateral="{e0}" A="{TAPER_A[0][1]}"/>'
        f'<station at="{mid[0]}" A="{mid[1]}"/>'
        f'<station at="1" EI="{e1}" EI_lateral="{e1}" A="{TAPER_A[2][1]}"/>'
    )
    body = f"""
  <link name="base"/>
  <joint name="j" type="revolute"><parent link="base"/><child link="arm"/>
    <origin xyz="0 0 0"/><axis xyz="0 -1 0"/>
    <limit lower="-1.6" upper="1.6" effort="1" velocity="1"/></joint>
  <link name="arm"><inertial><origin xyz="{COLUMN_L * _area_centre()} 0 0"/>
      <mass value="{mass}"/><inertia ixx="1" ixy="0" ixz="0" iyy="1" iyz="0" izz="1"/>
    </inertial><beam>{stations}</beam></link>
  <joint name="tip_joint" type="fixed"><parent link="arm"/><child link="tip"/>
    <origin xyz="{COLUMN_L} 0 0"/></joint>
  <link name="tip"/>
"""
    return boomkit.load(write_urdf(body))


def _tapered_critical(kind: str) -> float:
    """The tapered column's critical tip load or total weight [N], by shooting (independent).

    (EI θ′)′ + N(x) θ = 0 with θ(0) = 0 and no moment at the tip, N the compression
    (the tip load, or the weight outboard of x following the area): the least load at
    which the moment EI θ′ that a unit root moment leaves at the tip vanishes.
    """
    from scipy.integrate import solve_ivp
    from scipy.optimize import brentq

    def EI(x):
        return np.interp(x / COLUMN_L, [0.0, 1.0], TAPER_EI)

    at, area = np.array(TAPER_A).T
    # The weight beyond x per total weight: ∫ₓᴸ A / ∫₀ᴸ A (A piecewise linear).
    fine = np.linspace(0.0, 1.0, 20001)
    a = np.interp(fine, at, area)
    beyond = np.concatenate([[0.0], np.cumsum((a[1:] + a[:-1]) / 2.0 * np.diff(fine))])
    beyond = (beyond[-1] - beyond) / beyond[-1]

    def tip_moment(load: float) -> float:
        def rhs(x, y):
            N = load if kind == "tip" else load * np.interp(x / COLUMN_L, fine, beyond)
            return [y[1] / EI(x), -N * y[0]]

        sol = solve_ivp(rhs, (0.0, COLUMN_L), [0.0, 1.0], rtol=1e-12, atol=1e-14)
        return float(sol.y[1, -1])

    guess = EULER if kind == "tip" else SELF_WEIGHT_CRITICAL
    return float(brentq(tip_moment, 0.8 * guess, 3.0 * guess, xtol=1e-10 * guess))


@pytest.mark.parametrize(
    ("kind", "ratio"), [("tip", 0.7), ("tip", 0.9), ("weight", 0.7), ("weight", 0.9)]
)
def test_a_tapered_column_matches_the_corotational_fe(write_urdf, kind, ratio):
    """EI 2:1 root to tip (and the weight following a tapered area): within 0.1 % of the FE."""
    critical = _tapered_critical(kind)
    g = float(np.linalg.norm(_tapered_column(write_urdf, 1.0).engine().case.gravity))
    P = ratio * critical
    boom = _tapered_column(write_urdf, 1e-3 if kind == "tip" else P / g)
    load = boomkit.Load(payload=P / g if kind == "tip" else 0.0, tip_force=(LATERAL * P, 0, 0))
    state = boom.pose(UPRIGHT, load=load, theory="second-order", allow_outside_limits=True)
    fe, fe_error = _converged_fe(boom, load)
    assert fe_error < 3e-4
    assert np.linalg.norm(state.deviation_vector - fe) < 1e-3 * np.linalg.norm(fe)
    assert 2 <= state.iterations <= 12


@pytest.mark.parametrize("kind", ["tip", "weight"])
def test_a_tapered_column_buckles_at_its_critical_load(write_urdf, kind):
    """Stands at 0.98 of the shooting's critical load, is refused at 1.02 of it."""
    critical = _tapered_critical(kind)
    g = float(np.linalg.norm(_tapered_column(write_urdf, 1.0).engine().case.gravity))
    for ratio, stands in ((0.98, True), (1.02, False)):
        P = ratio * critical
        boom = _tapered_column(write_urdf, 1e-3 if kind == "tip" else P / g)
        load = boomkit.Load(payload=P / g if kind == "tip" else 0.0, tip_force=(LATERAL * P, 0, 0))
        if stands:
            boom.pose(UPRIGHT, load=load, theory="second-order", allow_outside_limits=True)
        else:
            with pytest.raises(boomkit.BoomkitError, match="past buckling"):
                boom.pose(UPRIGHT, load=load, theory="second-order", allow_outside_limits=True)


def test_a_telescopic_tapered_arm_in_second_order_is_the_fixed_arm_of_its_span(write_urdf):
    """Its beam-column map is built per pose (in chunks), the fixed arm's once: the same."""
    from test_sections import _reach_urdf

    tele = _reach_urdf(write_urdf, "t.urdf", "prismatic", 3.0)
    q = np.tile(np.array([[0.0, 0.0], [0.0, 1.5], [0.3, 2.5]]), (30, 1))  # 90: two chunks
    batch = tele.engine(boomkit.Load(payload=500.0), theory="second-order").evaluate(q)
    for k, qk in enumerate(q[:3]):
        fixed = _reach_urdf(write_urdf, "f.urdf", "fixed", float(3.0 + qk[1]))
        engine = fixed.engine(boomkit.Load(payload=500.0), theory="second-order")
        want = engine.evaluate(qk[:1][None]).tip_displacement[0, 0]
        for got in batch.tip_displacement[k::3, 0]:
            np.testing.assert_allclose(got, want, rtol=1e-9, atol=1e-9 * np.abs(want).max())
