"""Loads scoped to links and span positions, against closed forms, RNEA and OpenSees frames.

At the bundled booms' stiffness boomkit's linear theory and a linear FE frame differ by
0.4–0.7 % whatever the load (boomkit composes the bent chain with finite section
rotations, a linear FE does not): the load model is judged where the two theories
coincide — the booms made 1000 times stiffer, where a linear FE must agree — and at the
true stiffness against the corotational FE with second-order statics.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from checks import assert_beam_loads_balance
from conftest import ROOT

import boomkit
from boomkit.loads import Density, LineMass, PointForce, PointMass, Site, Wind

fe_opensees = pytest.importorskip(
    "fe_opensees", reason="OpenSeesPy needs Debian's libblas3 and liblapack3"
)

G = 9.81
#: (boom, joint angles [deg], load): scoped line masses, point masses and forces along
#: spans, scoped winds and densities, at extended, raised and folded poses.
CASES = [
    (
        "boom_24m_3r",
        (0, 5, -5, 35),
        boomkit.Load(LineMass(29.5, ("boom2",)), PointMass(350.0, Site("boom3", 1.0))),
    ),
    (
        "boom_24m_3r",
        (0, 53, -73, -49),
        boomkit.Load(
            PointMass(500.0, Site("boom1", 0.5)),
            PointForce((0.0, 800.0, -300.0), Site("boom2", 0.3)),
        ),
    ),
    (
        "boom_24m_3r",
        (0, 37, -5, 35),
        boomkit.Load(Wind(250.0, links=("boom1", "boom2")), Density(9000.0, ("boom3",))),
    ),
    (
        "boom_36m_4r",
        (0, 10, -10, -5, 20),
        boomkit.Load(
            LineMass(29.5, ("boom2", "boom3", "boom4")),
            PointMass(200.0, Site("boom4", 0.25)),
            payload=100.0,
        ),
    ),
]


def _urdf(name: str) -> Path:
    """A bundled boom's URDF; the 36 m and 52 m booms as bundled before issue 19.

    These tests are of the load terms; the booms bundled now (tapered, cylinder-driven,
    compliant) are judged against OpenSees in test_bundled_fe.
    """
    legacy = ROOT / "tests" / "data" / "legacy" / f"{name}_uniform.urdf"
    return legacy if legacy.exists() else ROOT / "urdf" / f"{name}.urdf"


def _stiffened(name: str, tmp_path: Path, factor: float = 1000.0) -> boomkit.Boom:
    """The bundled boom with every stiffness multiplied by ``factor`` (a beam side file).

    The 36 m boom as bundled before issue 19 (uniform, moment-driven): its drives'
    stiffness is no beam property a side file scales (test_bundled_fe judges the boom
    bundled now).
    """
    boom = boomkit.load(_urdf(name))
    lines = []
    for link in boom.flex_links:
        s = link.spec
        lines.append(f"[{link.name}]")
        lines.append(f"EI = {s.EI * factor!r}\nEI_lateral = {s.EI_lateral * factor!r}")
        lines.append(f"A = {s.A!r}")
        for key in ("EA", "GJ"):
            value = getattr(s, key)
            if np.isfinite(value):
                lines.append(f"{key} = {value * factor!r}")
    side = tmp_path / f"{name}_stiff.toml"
    side.write_text("\n".join(lines) + "\n")
    return boomkit.load(_urdf(name), side)


@pytest.mark.parametrize(("name", "q_deg", "load"), CASES)
def test_scoped_loads_match_the_linear_fe_in_the_small_deflection_limit(
    name, q_deg, load, tmp_path
):
    """With the booms 1000× stiffer the deviation vector is within 0.2 % of the linear FE's."""
    boom = _stiffened(name, tmp_path)
    q = np.radians(q_deg)
    state = boom.pose(q, load=load)
    fe = fe_opensees.opensees_endpoint_displacement(boom, q, load, 16)
    assert np.linalg.norm(fe) > 1e-5  # the loads really bend the stiff boom
    assert np.linalg.norm(state.deviation_vector - fe) < 2e-3 * np.linalg.norm(fe)


@pytest.mark.parametrize(("name", "q_deg", "load"), CASES)
def test_scoped_loads_match_the_corotational_fe_in_second_order(name, q_deg, load):
    """At the true stiffness second-order statics are within 0.2 % of the corotational FE."""
    boom = boomkit.load(ROOT / "urdf" / f"{name}.urdf")
    q = np.radians(q_deg)
    state = boom.pose(q, load=load, theory="second-order")
    fe = fe_opensees.opensees_endpoint_displacement(boom, q, load, 16, corotational=True)
    assert np.linalg.norm(state.deviation_vector - fe) < 2e-3 * np.linalg.norm(fe)


@pytest.mark.parametrize(("name", "q_deg", "load"), CASES)
def test_scoped_loads_balance_rnea(name, q_deg, load):
    """Each link's cantilever loads balance its joint's RNEA wrench, scoped loads included.

    Of moment-driven booms (where a cylinder drives a joint, the link's loads balance what
    the pin carries: test_drives).
    """
    boom = boomkit.load(_urdf(name))
    assert_beam_loads_balance(
        boom, np.radians(q_deg), load, force_tol={"atol": 1e-6}, moment_tol={"atol": 1e-5}
    )


def test_point_mass_along_a_cantilever_sags_as_the_closed_form(write_urdf, cantilever_urdf):
    """A point mass P at a = f·L on a horizontal cantilever adds P g a²(3L − a)/(6EI) at its tip."""
    mass, length, ei = 40.0, 3.0, 2.0e5
    boom = boomkit.load(write_urdf(cantilever_urdf(f'EI="{ei}"', mass, length)))
    bare = boom.pose([0.0])
    for fraction, p in ((0.25, 7.0), (0.5, 3.0), (1.0, 5.0)):
        loaded = boom.pose([0.0], load=boomkit.Load(PointMass(p, Site("arm", fraction))))
        a = fraction * length
        added = p * G * a**2 * (3 * length - a) / (6 * ei)
        got = (
            loaded.links[0].elastic_tip_displacement[2] - bare.links[0].elastic_tip_displacement[2]
        )
        assert got == pytest.approx(-added, rel=1e-12)
        # Pinocchio sees the mass: the holding torque grows by P g a.
        assert abs(loaded.gravity_torque[0] - bare.gravity_torque[0]) == pytest.approx(
            p * G * a, rel=1e-12
        )


def test_point_force_along_a_cantilever_bends_as_the_closed_form(write_urdf, cantilever_urdf):
    """A sideways point force F at a = f·L deflects the tip by F a²(3L − a)/(6EI_lateral)."""
    length, ei, lateral = 3.0, 2.0e5, 5.0e4
    body = cantilever_urdf(f'EI="{ei}" EI_lateral="{lateral}"', 1e-9, length)
    boom = boomkit.load(write_urdf(body))
    force, fraction = 40.0, 0.4
    state = boom.pose(
        [0.0], load=boomkit.Load(PointForce((0.0, force, 0.0), Site("arm", fraction)))
    )
    a = fraction * length
    assert state.links[0].elastic_tip_displacement[1] == pytest.approx(
        force * a**2 * (3 * length - a) / (6 * lateral), rel=1e-12
    )


def test_line_mass_on_some_links_equals_it_on_all_when_all_are_named(boom):
    """A line mass scoped to every flexible link is the unscoped one, to the last digit."""
    q = np.radians([0, 20, -40, 10])
    names = tuple(f.name for f in boom.flex_links)
    every = boom.pose(q, load=boomkit.Load(line_mass=29.5))
    named = boom.pose(q, load=boomkit.Load(LineMass(29.5, names)))
    np.testing.assert_array_equal(every.deviation_vector, named.deviation_vector)


def test_a_scoped_line_mass_bends_only_what_carries_it(boom):
    """A line mass on the last link leaves the other links' own loads as they were inboard of it."""
    q = np.radians([0, 20, -40, 10])
    bare = boom.pose(q)
    loaded = boom.pose(q, load=boomkit.Load(LineMass(29.5, ("boom3",))))
    assert loaded.deviation > bare.deviation
    b3 = loaded.link("boom3").load
    assert b3.q_root[1] != pytest.approx(bare.link("boom3").load.q_root[1])
    # boom1 and boom2 carry no distributed line mass of their own.
    for name in ("boom1", "boom2"):
        np.testing.assert_allclose(loaded.link(name).load.q_root, bare.link(name).load.q_root)


def test_a_load_on_a_link_that_does_not_bend_is_refused(boom):
    """A span position on a rigid link, or a link that does not exist, names the flexible links."""
    with pytest.raises(boomkit.LoadError, match="not a flexible link.*boom1, boom2, boom3"):
        boom.pose(np.zeros(4), load=boomkit.Load(PointMass(10.0, Site("turret", 0.5))))
    with pytest.raises(boomkit.LoadError, match="not a flexible link"):
        boom.pose(np.zeros(4), load=boomkit.Load(LineMass(1.0, ("boom9",))))


def test_a_point_mass_at_a_frame_is_the_payload_there(boom):
    """A point mass at the endpoint frame is the payload, to the last digit."""
    q = np.radians([0, 20, -40, 10])
    frame = boom.default_frame
    payload = boom.pose(q, load=boomkit.Load(payload=300.0))
    point = boom.pose(q, load=boomkit.Load(PointMass(300.0, Site(frame=frame))))
    np.testing.assert_allclose(point.deviation_vector, payload.deviation_vector, rtol=1e-12)
    np.testing.assert_allclose(point.static_torque, payload.static_torque, rtol=1e-12)
