"""The boom generator and the bundled multi-section booms."""

from __future__ import annotations

import re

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
def test_bundled_booms_sag_a_few_hundred_millimetres(tmp_path, name, sections, reach):
    """Extended and horizontal, the bundled booms bend 0.2–0.5 m, and as much again by the oil."""
    boom = boomkit.load(ROOT / "urdf" / f"{name}.urdf")
    assert len(boom.flex_links) == sections
    state = boom.pose(np.zeros(sections + 1))
    assert state.endpoint_rigid[0] == pytest.approx(reach)
    assert 0.2 < state.deviation < 1.0
    # Rigid cylinders and joints: the links' own bending.
    text = (ROOT / "urdf" / f"{name}.urdf").read_text()
    rigid = re.sub(r' stiffness="[^"]*"', "", re.sub(r"\s*<compliance [^>]*/>", "", text))
    assert "<compliance" not in rigid and ' stiffness="' not in rigid
    path = tmp_path / f"{name}_rigid.urdf"
    path.write_text(rigid)
    bending = boomkit.load(path).pose(np.zeros(sections + 1)).deviation
    assert 0.2 < bending < 0.5 and 0.3 < (state.deviation - bending) / bending < 1.5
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


#: The 36 m spec as bundled before issue 19 (uniform boxes, which the cases patch).
SPEC36 = ROOT / "tests" / "data" / "legacy" / "boom_36m_4r_uniform.toml"


@pytest.mark.parametrize(
    ("old", "new", "key", "message"),
    [
        (
            "height = 1.10, width = 0.60, web = 0.010, flange = 0.015",
            "height = 1100, width = 600, web = 10, flange = 15",
            "section[1].box.height",
            "box height 1100 m is beyond any boom's: millimetres where metres are meant? "
            "give 0.01–10 m",
        ),
        ("length = 9.5", "length = 9500", "section[1].length", "give 0.1–200 m"),
        ("web = 0.010", "web = 0.6", "section[1].box.web", "plate thickness 0.6 m"),
        ("height = 1.10", "height = 1e-9", "section[1].box.height", "a unit slip? give 0.01"),
        (
            "equivalent_density = 9000 }",
            "equivalent_density = 9e6 }",
            "section[1].material.equivalent_density",
            "g/m³ where kg/m³ is meant?",
        ),
        ("line_mass = 20", "line_mass = 20000", "section[1].line_mass", "g/m where kg/m"),
        ("mass = 120", "mass = 120000", "end_hose.mass", "grams where kg are meant?"),
        ("turret_mass = 2500", "turret_mass = 2.5e9", "slew.turret_mass", "give 0–1e+07 kg"),
        ('fold = "R"', "fold = 1", "section[2].fold", "must be 'R' (folds under"),
        ('fold = "R"', "fold = 2", "section[2].fold", "or 'Z' (folds over it, 0…180°), got 2"),
        ('fold = "R"', "fold = 'X'", "section[2].fold", "got 'X'"),
        ('fold = "R"', "fold = [1]", "section[2].fold", "got [1]"),
        ("range_deg = [-180, 40]", "range_deg = [0, 40]", "section[4].range_deg", "never folds"),
        ('fold = "R"\nrange_deg = [-180, 40]', 'fold = "Z"\nrange_deg = [-180, 0]',
         "section[4].range_deg", "over the one before, as fold = 'Z' says"),
    ],
)  # fmt: skip
def test_implausible_spec_values_are_refused_with_the_bounds(
    tmp_path, capsys, old, new, key, message
):
    """A number beyond any boom is refused, naming the key, the bounds and the likely slip.

    A spec in millimetres wrote a 7,900 m², 3e8 kg boom that sagged 0.0 mm. A fold that is
    no direction, or one its range_deg contradicts, is refused too. Nothing is written.
    """
    text = SPEC36.read_text()
    assert old in text
    path = tmp_path / "s.toml"
    path.write_text(text.replace(old, new, 1))
    with pytest.raises(SpecError) as err:
        read_spec(path)
    assert f"'{key}'" in str(err.value) and message in str(err.value), str(err.value)
    out = tmp_path / "o.urdf"
    assert main(["make-urdf", str(path), "-o", str(out)]) == 2 and not out.exists()
    assert message in capsys.readouterr().err


def test_properties_in_mm_units_are_refused(tmp_path):
    """A section's A in mm² (28000 for 0.028 m²) or I in mm⁴ is refused with the slip named."""
    base = BASE.replace(
        "box = { height = 0.8, width = 0.5, web = 0.01, flange = 0.012 }",
        "properties = { A = 0.028, I = 3.7e-3 }",
    )
    for old, new, words in (("A = 0.028", "A = 28000", "mm² where m² is meant?"),
                            ("I = 3.7e-3", "I = 3.7e9", "mm⁴ where m⁴ is meant?")):  # fmt: skip
        path = tmp_path / "s.toml"
        path.write_text(base.replace(old, new))
        with pytest.raises(SpecError, match=words):
            read_spec(path)
    path.write_text(base)
    assert read_spec(path).sections[0].A == 0.028


TAPERED = """
[[section]]
name = "arm"
length = 12
material = { E = 2.06e11, density = 7850, yield_strength = 355e6 }
box = { height = [1.10, 0.80], width = [0.60, 0.50], web = 0.010, flange = [0.015, 0.010] }
line_mass = 30
[end_hose]
mass = 200
"""


def _exact_box_sag(length: float, line_mass: float, tip_mass: float, g: float) -> float:
    """Tip sag of the exactly tapered box of TAPERED, by direct integration (scipy quad)."""
    from scipy.integrate import quad

    def props(x: float) -> dict[str, float]:
        f = x / length
        return section_properties(1.10 - 0.30 * f, 0.60 - 0.10 * f, 0.010, 0.015 - 0.005 * f)

    def w(s: float) -> float:
        return (7850 * props(s)["A"] + line_mass) * g

    def moment(xi: float) -> float:
        return quad(lambda s: w(s) * (s - xi), xi, length)[0] + tip_mass * g * (length - xi)

    def integrand(xi: float) -> float:
        return (length - xi) * moment(xi) / (2.06e11 * props(xi)["I"])

    return quad(integrand, 0, length, epsabs=0, epsrel=1e-11)[0]


def test_tapered_box_sags_within_a_tenth_of_a_percent_of_the_exact_box(tmp_path):
    """make-urdf's stations put the sag of a tapered box within 0.1 % of the exact box's.

    The exact box: every dimension linear along the span, I(x) and A(x) from them at
    every point, its own weight ρ A(x) g plus the line mass, the end hose at the tip.
    """
    path = tmp_path / "t.toml"
    path.write_text(TAPERED)
    boom = write_urdf(read_spec(path), tmp_path / "t.urdf")
    spec = boom.flex_links[0].spec
    assert 3 <= len(spec.stations) <= 65 and spec.tapered("EI") and spec.tapered("A")
    g = float(np.linalg.norm(boom.engine(boomkit.Load()).case.gravity))
    sag = -boom.pose(np.zeros(2)).deviation_vector[2]
    exact = _exact_box_sag(12.0, 30.0, 200.0, g)
    assert abs(sag / exact - 1.0) < 1e-3, (sag, exact)
    # The stations are the exact box's section properties at their fractions.
    for st in spec.stations:
        f = st.at
        want = section_properties(1.10 - 0.30 * f, 0.60 - 0.10 * f, 0.010, 0.015 - 0.005 * f)
        assert st.get("EI") == pytest.approx(2.06e11 * want["I"], rel=1e-9)
        assert st.get("W") == pytest.approx(want["I"] / ((1.10 - 0.30 * f) / 2), rel=1e-9)
        assert st.get("W_lateral") == pytest.approx(
            want["I_lateral"] / ((0.60 - 0.10 * f) / 2), rel=1e-9
        )
    assert spec.f_y == 355e6


def test_uniform_box_gets_section_moduli_and_yield_strength(tmp_path):
    """W = I/(h/2), W_lateral = I_lateral/(b/2) for every box; f_y only when given."""
    path = tmp_path / "u.toml"
    path.write_text(BASE.replace("density = 7850", "density = 7850, yield_strength = 4.6e8"))
    spec = write_urdf(read_spec(path), tmp_path / "u.urdf").flex_links[0].spec
    props = section_properties(0.8, 0.5, 0.01, 0.012)
    assert spec.W == pytest.approx(props["I"] / 0.4, rel=1e-5)
    assert spec.W_lateral == pytest.approx(props["I_lateral"] / 0.25, rel=1e-5)
    assert spec.f_y == 4.6e8 and not spec.stations
    path.write_text(BASE)
    assert write_urdf(read_spec(path), tmp_path / "v.urdf").flex_links[0].spec.f_y is None


@pytest.mark.parametrize(
    ("old", "new", "key", "message"),
    [
        ("height = 0.8", "height = [0.8]", "section[1].box.height", "[root, tip] pair"),
        ("height = 0.8", "height = [0.8, 800]", "section[1].box.height", "millimetres"),
        ("height = 0.8", "height = [0.8, -0.5]", "section[1].box.height", "must be > 0"),
        ("height = 0.8", "height = [0.8, 'x']", "section[1].box.height", "must be a number"),
        ("flange = 0.012", "flange = [0.012, 0.45]", "section[1].box.flange", "at its tip"),
        ("density = 7850", "density = 7850, yield_strength = 355",
         "section[1].material.yield_strength", "beyond any boom"),
    ],
)  # fmt: skip
def test_bad_tapered_box_or_yield_strength_is_refused(tmp_path, old, new, key, message):
    """A pair that is no pair, an end beyond the bounds, walls too thick at one end."""
    path = tmp_path / "s.toml"
    path.write_text(BASE.replace(old, new))
    with pytest.raises(SpecError) as err:
        read_spec(path)
    assert f"'{key}'" in str(err.value) and message in str(err.value), str(err.value)
    assert main(["make-urdf", str(path), "-o", str(tmp_path / "o.urdf")]) == 2


def test_vary_scales_both_ends_of_a_pair():
    """--vary on a [root, tip] pair sets the root and keeps the taper ratio."""
    from boomkit.sweep import set_key

    data = {"section": [{"box": {"height": [1.0, 0.8], "width": 0.5}}]}
    set_key(data, "section.1.box.height", 1.25, "t")
    set_key(data, "section.1.box.width", 0.6, "t")
    assert data["section"][0]["box"] == {"height": [1.25, 1.0], "width": 0.6}
