"""Load terms and load cases: classic constructor, terms, columns, parsing, a kind of one's own."""

from __future__ import annotations

import argparse
import math
import pickle
from collections.abc import Iterator
from dataclasses import dataclass
from typing import ClassVar

import numpy as np
import pytest
from conftest import ROOT
from hypothesis import given, settings
from hypothesis import strategies as st

import boomkit
from boomkit import loads
from boomkit.loads import (
    Context,
    Density,
    ForcePerLength,
    LineMass,
    LoadTerm,
    Payload,
    PointForce,
    PointMass,
    Site,
    TipForce,
    Wind,
)

G = 9.81


def test_the_classic_constructor_makes_the_same_case_as_terms():
    """``Load(density=…, payload=…)`` equals the case made of the terms, and hashes alike."""
    classic = boomkit.Load(density=7000, payload=200, line_mass=29.5, wind_pressure=250)
    terms = boomkit.Load(Density(7000), Payload(200), LineMass(29.5), Wind(250))
    assert classic == terms and hash(classic) == hash(terms)
    assert classic.density == 7000 and classic.payload == 200 and classic.line_mass == 29.5
    assert {classic: 1}[terms] == 1


def test_terms_that_load_nothing_are_left_out():
    """A zero payload, line mass, wind or tip force is no term: ``Load(payload=0) == Load()``."""
    assert boomkit.Load(payload=0, line_mass=0, wind_pressure=0, tip_force=(0, 0, 0)) == (
        boomkit.Load()
    )
    assert boomkit.Load().terms == ()


def test_a_load_pickles_and_is_immutable():
    """A load case survives pickling (it travels to workers) and cannot be changed."""
    load = boomkit.Load(LineMass(29.5, ("boom2",)), PointMass(350, Site("boom3", 1.0)))
    assert pickle.loads(pickle.dumps(load)) == load
    with pytest.raises(AttributeError):
        load.terms = ()  # type: ignore[misc]


def test_describe_names_every_term_with_its_scope():
    """The description lists each term, scopes and sites included, URDF masses first."""
    load = boomkit.Load(
        LineMass(29.5, ("boom1", "boom2")),
        PointMass(350, Site("boom3", 0.5)),
        PointForce((0, 500, 0), Site("boom2", 1.0)),
        payload=100,
    )
    assert load.describe() == (
        "URDF masses, payload 100 kg, line mass 29.5 kg/m on boom1, boom2, point mass 350 kg "
        "at boom3:0.5, point force (0, 500, 0) N at boom2:1"
    )
    assert boomkit.Load(density=7000).describe() == "density 7000 kg/m³"


def test_to_dict_lists_the_terms_and_keeps_the_classic_fields():
    """The JSON of a load case has its terms with scopes, and the classic fields beside."""
    data = boomkit.Load(LineMass(29.5, ("boom2",)), PointMass(350, Site("boom3", 1.0))).to_dict()
    assert data["terms"] == [
        {"kind": "line_mass", "per_length": 29.5, "links": ["boom2"]},
        {"kind": "point_mass", "mass": 350.0, "at": {"link": "boom3", "fraction": 1.0}},
    ]
    assert data["line_mass"] == 0.0 and data["density"] is None


def test_study_columns_keep_the_three_classic_ones_first():
    """Every study leads with density, payload, line mass; other kinds add columns when used."""
    names, rows = loads.study_columns([boomkit.Load(), boomkit.Load(density=7000, payload=5)])
    assert names == ["density_kg_m3", "payload_kg", "line_mass_kg_m"]
    assert rows == [[None, 0.0, 0.0], [7000.0, 5.0, 0.0]]
    names, rows = loads.study_columns(
        [boomkit.Load(wind_pressure=250), boomkit.Load(PointMass(350, Site("boom2", 0.5)))]
    )
    assert names[3:] == [
        "wind_pressure_Pa",
        "wind_direction_x",
        "wind_direction_y",
        "wind_direction_z",
        "point_mass@boom2:0.5_kg",
    ]
    assert rows[0][3:] == [250.0, 0.0, 1.0, 0.0, 0.0]
    assert rows[1][3:] == [0.0, 0.0, 0.0, 0.0, 350.0]
    assert all(loads.column_kind(n) is not None for n in names)
    assert loads.column_kind("deviation_m") is None and loads.column_kind("q0_deg") is None


@pytest.mark.parametrize(
    ("make", "message"),
    [
        (lambda: boomkit.Load(payload=-1), "payload must be a mass ≥ 0"),
        (lambda: boomkit.Load(payload="x"), "payload must be a number"),  # type: ignore[arg-type]
        (lambda: boomkit.Load(density=7.85), "lighter than any boom material"),
        (lambda: boomkit.Load(line_mass=math.inf), "line mass must be ≥ 0"),
        (lambda: boomkit.Load(tip_force=(1, 2)), "finite 3-vector"),
        (lambda: boomkit.Load(wind_pressure=1e9), "beyond any boom's load"),
        (lambda: PointMass(10, Site("boom2", 1.5)), "fraction of its span from 0 to 1"),
        (lambda: LineMass(1.0, ("boom1", "")), "links must be link names"),
        (lambda: boomkit.Load(Payload(5), payload=5), "give each load once"),
        (lambda: boomkit.Load("density"), "made of load terms"),  # type: ignore[arg-type]
    ],
)
def test_bad_terms_are_refused_by_name(make, message):
    """An invalid value is a LoadError that names what is wrong."""
    with pytest.raises(boomkit.LoadError, match=message):
        make()


@pytest.mark.parametrize(
    ("cls", "text", "term"),
    [
        (LineMass, "29.5@boom1,boom2", LineMass(29.5, ("boom1", "boom2"))),
        (LineMass, "29.5", LineMass(29.5)),
        (Density, "9000@boom3", Density(9000, ("boom3",))),
        (PointMass, "350@boom2:0.5", PointMass(350, Site("boom2", 0.5))),
        (PointMass, "350@end_outlet", PointMass(350, Site(frame="end_outlet"))),
        (PointForce, "1 -2 3e2@boom2:1", PointForce((1, -2, 300), Site("boom2", 1.0))),
        (TipForce, "0 0 -100", TipForce((0, 0, -100))),
        (Wind, "250@boom1", Wind(250, links=("boom1",))),
    ],
)
def test_command_line_values_parse_to_terms(cls, text, term):
    """Each kind reads the value its option writes."""
    assert cls.parse(text) == term


@pytest.mark.parametrize(
    ("cls", "text", "message"),
    [
        (PointMass, "350", "say where it acts"),
        (PointMass, "350@boom2:half", "fraction of its span"),
        (PointMass, "x@boom2:0.5", "not a number"),
        (LineMass, "29.5@boom1,,boom2", "link names separated by commas"),
        (PointForce, "1 2@boom2:0.5", "three numbers"),
    ],
)
def test_bad_command_line_values_say_what_to_write(cls, text, message):
    """A malformed value is refused with the form it should have."""
    with pytest.raises(boomkit.LoadError, match=message):
        cls.parse(text)


@settings(max_examples=200, deadline=None)
@given(st.text(max_size=40), st.sampled_from(sorted(loads.TERMS)))
def test_any_text_parses_to_a_term_or_a_load_error(text, kind):
    """Whatever is written after a load option, it is a valid term or a LoadError, never a crash."""
    cls = loads.TERMS[kind]
    try:
        term = cls.parse(text)
    except boomkit.LoadError:
        return
    assert isinstance(term, cls)
    assert boomkit.Load(term).describe()


def test_the_options_of_every_kind_make_the_load_cases():
    """The registry's options give one case per combination of a study's case values."""
    parser = argparse.ArgumentParser()
    loads.add_load_arguments(parser, many=True)
    args = parser.parse_args(
        ["--density", "7000", "9000", "--payload", "0", "200", "--line-mass", "29.5@boom2",
         "--point-mass", "350@boom3:1", "--tip-force", "0", "0", "-10"]
    )  # fmt: skip
    cases = loads.load_cases_from_arguments(args, many=True)
    assert [(c.density, c.payload) for c in cases] == [
        (7000, 0),
        (7000, 200),
        (9000, 0),
        (9000, 200),
    ]
    assert all(c.of(LineMass) == (LineMass(29.5, ("boom2",)),) for c in cases)
    assert all(c.tip_force == (0, 0, -10) for c in cases)


# -- a load kind of one's own, defined here and nowhere in the package -------------------
@dataclass(frozen=True)
class Ice(LoadTerm):
    """Ice on the links: a vertical force per length [N/m] (a test's own load kind)."""

    per_length: float
    links: tuple[str, ...] | None = None

    kind: ClassVar[str] = "ice"
    flag: ClassVar[str] = "--ice"
    metavar: ClassVar[str] = "N_PER_M[@LINKS]"
    help: ClassVar[str] = "ice weight along the flexible links [N/m]"
    prefixes: ClassVar[tuple[str, ...]] = ("ice_", "ice@")

    def forces(self, ctx: Context) -> Iterator[ForcePerLength]:
        """Its weight per length, straight down, on each link in scope."""
        for k in ctx.link_indices(self.links):
            yield ForcePerLength(k, np.array([0.0, 0.0, -self.per_length]))

    def describe(self) -> str:
        """``ice 300 N/m``."""
        return f"ice {self.per_length:g} N/m" + loads.base.scope_words(self.links)

    def columns(self) -> dict[str, float | None]:
        """``ice_N_m`` (``ice@boom2_N_m`` when scoped)."""
        scope = "" if self.links is None else "@" + "+".join(self.links)
        return {f"ice{scope}_N_m": self.per_length}

    @classmethod
    def parse(cls, text: str) -> Ice:
        """``300`` or ``300@boom2``."""
        value, links = loads.base.parse_links(cls.flag, text)
        return cls(loads.base.parse_number(cls.flag, value), links)


def test_a_kind_defined_in_a_test_bends_the_boom_as_the_equivalent_line_mass(boom):
    """Ice of w N/m on boom2 deflects the boom as a line mass of w/g kg/m there, to 1e-12."""
    q = np.radians([0, 20, -40, 10])
    ice = boom.pose(q, load=boomkit.Load(Ice(29.5 * G, ("boom2",))))
    mass = boom.pose(q, load=boomkit.Load(LineMass(29.5, ("boom2",))))
    np.testing.assert_allclose(ice.deviation_vector, mass.deviation_vector, rtol=1e-12)
    np.testing.assert_allclose(ice.static_torque, mass.static_torque, rtol=1e-12)
    assert ice.deviation > boom.pose(q).deviation


def test_a_kind_defined_in_a_test_passes_the_fe_check(tmp_path):
    """The FE peer places the test's own kind from its hooks; boomkit agrees within 0.2 %."""
    fe_opensees = pytest.importorskip("fe_opensees", reason="OpenSeesPy needs libblas3")
    from test_scoped_loads import _stiffened

    boom = _stiffened("boom_24m_3r", tmp_path)
    q = np.radians([0, 37, -5, 35])
    load = boomkit.Load(Ice(400.0, ("boom1", "boom3")), payload=50)
    state = boom.pose(q, load=load)
    fe = fe_opensees.opensees_endpoint_displacement(boom, q, load, 16)
    assert np.linalg.norm(state.deviation_vector - fe) < 2e-3 * np.linalg.norm(fe)


def test_a_kind_defined_in_a_test_goes_through_a_study(boom):
    """``Boom.study`` evaluates the test's own kind as ``Boom.pose`` does, pose for pose."""
    q = np.radians([[0, 20, -40, 10], [0, 60, -90, -30]])
    load = boomkit.Load(Ice(300.0, ("boom2", "boom3")))
    arrays, _ = boom.study(q, load=load)
    for i in range(2):
        np.testing.assert_allclose(
            arrays.endpoint_deflected[i], boom.pose(q[i], load=load).endpoint_deflected, atol=1e-12
        )


def test_bundled_boom_urdfs_take_every_builtin_kind():
    """Every built-in kind, scoped where it can be, evaluates on the 52 m boom."""
    boom = boomkit.load(ROOT / "urdf" / "boom_52m_5rz.urdf")
    links = [f.name for f in boom.flex_links]
    load = boomkit.Load(
        Density(8000, (links[0],)),
        Payload(100),
        LineMass(29.5, tuple(links[1:])),
        Wind(200, (0, 1, 0), (links[-1],)),
        TipForce((0, 0, -50)),
        PointMass(120, Site(links[2], 0.5)),
        PointForce((0, 30, 0), Site(links[3], 0.75)),
    )
    state = boom.pose(np.radians([0, 40, -30, -20, -10, -10]), load=load)
    assert state.deviation > 0 and len(state.to_dict()["load"]["terms"]) == 7  # type: ignore[index]
