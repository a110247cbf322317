"""The boom generator and the bundled multi-section booms."""

from __future__ import annotations

import numpy as np
import pytest
from conftest import ROOT

import boomkit
from boomkit.cli import main
from boomkit.generator import SpecError, read_spec, section_properties, urdf_text, write_urdf

SPECS = ROOT / "urdf" / "specs"


def test_box_properties_match_plate_by_plate_sums():
    """A, I and I_lateral of a box equal the sums over its four plates (parallel axes)."""
    h, b, tw, tf = 1.1, 0.6, 0.010, 0.015
    props = section_properties(h, b, tw, tf)
    web_h = h - 2 * tf
    # Two flanges (b × tf) at ±(h − tf)/2, two webs (tw × web_h) at ±(b − tw)/2.
    area = 2 * b * tf + 2 * tw * web_h
    i_luff = 2 * (b * tf**3 / 12 + b * tf * ((h - tf) / 2) ** 2) + 2 * tw * web_h**3 / 12
    i_lat = 2 * tf * b**3 / 12 + 2 * (web_h * tw**3 / 12 + web_h * tw * ((b - tw) / 2) ** 2)
    assert props["A"] == pytest.approx(area, rel=1e-12)
    assert props["I"] == pytest.approx(i_luff, rel=1e-12)
    assert props["I_lateral"] == pytest.approx(i_lat, rel=1e-12)


def test_square_tube_torsion_constant_is_bredts():
    """For a square tube of side a and wall t, J = 4A_m²/∮ds/t = (a − t)³ t."""
    a, t = 0.5, 0.01
    assert section_properties(a, a, t, t)["J"] == pytest.approx((a - t) ** 3 * t, rel=1e-12)


@pytest.mark.parametrize("name", ["boom_36m_4r", "boom_52m_5rz"])
def test_bundled_booms_are_generated_from_their_specs(name):
    """The bundled URDFs are exactly what make-urdf writes from urdf/specs/."""
    spec = read_spec(SPECS / f"{name}.toml")
    assert (ROOT / "urdf" / f"{name}.urdf").read_text() == urdf_text(spec)


@pytest.mark.parametrize(
    ("name", "sections", "reach"), [("boom_36m_4r", 4, 36.0), ("boom_52m_5rz", 5, 52.0)]
)
def test_bundled_booms_sag_a_few_hundred_millimetres(name, sections, reach):
    """Fully extended and horizontal, the bundled booms sag 0.2–0.5 m, and compensate exactly."""
    boom = boomkit.load(ROOT / "urdf" / f"{name}.urdf")
    assert len(boom.flex_links) == sections
    state = boom.pose(np.zeros(sections + 1))
    assert state.endpoint_rigid[0] == pytest.approx(reach)
    assert 0.2 < state.deviation < 0.5
    spec = read_spec(SPECS / f"{name}.toml")
    for flex, section in zip(boom.flex_links, spec.sections, strict=True):
        assert flex.mass == pytest.approx(section.mass, rel=1e-5)
        assert flex.spec.EI == pytest.approx(section.E * section.I, rel=1e-5)


def test_rz_boom_folds_section_three_the_other_way():
    """In the RZ boom, section 3's joint folds over (positive range), the others under."""
    spec = read_spec(SPECS / "boom_52m_5rz.toml")
    assert spec.sections[2].upper > 0 and spec.sections[1].upper == 0.0


def test_make_urdf_writes_a_loadable_boom(tmp_path, capsys):
    """`boomkit make-urdf` writes a URDF that Pinocchio and yourdfpy load, and reports it."""
    out = tmp_path / "b.urdf"
    assert main(["make-urdf", str(SPECS / "boom_36m_4r.toml"), "-o", str(out)]) == 0
    assert "4 sections, reach 36.000 m" in capsys.readouterr().out
    assert len(boomkit.load(out).flex_links) == 4


BASE = """
[[section]]
length = 10
material = { E = 2.06e11, density = 7850 }
box = { height = 0.8, width = 0.5, web = 0.01, flange = 0.012 }
"""


@pytest.mark.parametrize(
    ("text", "key", "message"),
    [
        (BASE.replace("web = 0.01", "web = -0.01"), "section[1].box.web", "must be > 0"),
        (
            BASE.replace("web = 0.01", "web = 0.3"),
            "section[1].box.web",
            "thinner than half the width",
        ),
        (
            BASE.replace("flange = 0.012", "flange = 0.5"),
            "section[1].box.flange",
            "thinner than half the height",
        ),
        (
            BASE + "range_deg = [10, -10]\n",
            "section[1].range_deg",
            "lower 10 must be below upper -10",
        ),
        (
            BASE.replace("length = 10", "length = 10\ncolour = 'red'"),
            "section[1].colour",
            "unknown key",
        ),
        ("name = 'x'\n", "section", "give at least one [[section]]"),
        (BASE.replace("box =", "boxx ="), "section[1].boxx", "unknown key"),
        (BASE + '[end_hose]\nmass = "heavy"\n', "end_hose.mass", "must be a number"),
    ],
)
def test_bad_spec_is_refused_with_the_key_named(tmp_path, text, key, message):
    """Bad specs name the key that is wrong, through the library and the CLI (status 2)."""
    path = tmp_path / "s.toml"
    path.write_text(text)
    with pytest.raises(SpecError) as err:
        read_spec(path)
    assert f"'{key}'" in str(err.value) and message in str(err.value)
    assert main(["make-urdf", str(path), "-o", str(tmp_path / "o.urdf")]) == 2


def test_write_urdf_validates_by_loading_back(tmp_path):
    """write_urdf returns the loaded boom."""
    path = tmp_path / "s.toml"
    path.write_text(BASE)
    boom = write_urdf(read_spec(path), tmp_path / "o.urdf")
    assert boom.flex_links[0].length == 10
