"""Boom generator: a boom URDF with ``<beam>`` elements from a short TOML description.

A spec names the slewing joint and N sections. Each section has a length, a welded
box section (outer height and width, web and flange thickness) or its properties
directly (A, I, I_lateral, J), a material (E, and a density or an equivalent density),
a joint range or a fold direction, and optionally an added line mass (the pipeline)
and the hydraulic cylinder that drives its joint; an end hose hangs at the tip. The
luffing pivot sits ``[slew] height`` above the ground frame. Section properties of a
box, outer height h, width b, web (side plate) thickness t_w and flange (top and
bottom plate) thickness t_f:

* A = b h − (b − 2t_w)(h − 2t_f);
* I (luffing, about the horizontal axis) = [b h³ − (b − 2t_w)(h − 2t_f)³]/12;
* I_lateral (about the vertical axis) = [h b³ − (h − 2t_f)(b − 2t_w)³]/12;
* J, the torsion constant of a thin-walled closed section (Bredt–Batho):
  J = 4 A_m² / ∮ ds/t, with A_m = (b − t_w)(h − t_f) the area inside the wall's
  mid-line and ∮ ds/t = 2(b − t_w)/t_f + 2(h − t_f)/t_w (e.g. Young & Budynas,
  *Roark's Formulas for Stress and Strain*, 7th ed., table 10.7);
* the elastic section moduli W = I/(h/2) and W_lateral = I_lateral/(b/2).

Any box dimension may be a ``[root, tip]`` pair: it varies linearly along the section,
and the section's ``<beam>`` gets ``<station>`` elements, equally spaced and as many as
keep every stiffness, the area and the section moduli, interpolated linearly between
them, within :data:`STATION_TOLERANCE` of the exact box's (:func:`tapered_stations`);
the link's mass and centre of mass are the exact box's. ``material.yield_strength``
[Pa] is written as ``f_y``.
"""

from __future__ import annotations

import math
import re
import tomllib
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from boomkit import arguments
from boomkit.boom import Boom, load
from boomkit.errors import ArgumentError, BoomkitError, SpecError
from boomkit.files import read_text, write_checked
from boomkit.loads import MIN_DENSITY

__all__ = [
    "STATION_TOLERANCE",
    "BoomSpec",
    "CylinderSpec",
    "Section",
    "SpecError",
    "read_spec",
    "section_properties",
    "tapered_stations",
    "write_urdf",
]

#: Shear modulus of steel-like materials as a fraction of E (ν = 0.3: G = E / 2.6).
G_OVER_E = 1.0 / 2.6


@dataclass(frozen=True)
class CylinderSpec:
    """The hydraulic cylinder that drives a section's joint (``cylinder = {...}``).

    Attributes:
        base: its base on the section before (the turret for the first), (x, z) in that
            link's frame [m]: x along the span from its joint, z across it in the
            luffing plane (up when the section is level).
        rod: its rod end on this section, (x, z) in this section's frame [m].
        stiffness: its axial (oil column) stiffness [N/m]; ``None`` for a rigid one.
    """

    base: tuple[float, float]
    rod: tuple[float, float]
    stiffness: float | None = None


@dataclass(frozen=True)
class Section:
    """One boom section (link) and the joint that carries it.

    Attributes:
        name: link name.
        length: joint-to-joint length [m].
        A: section area [m²].
        I: second moment of area about the luffing axis [m⁴].
        I_lateral: second moment of area about the other transverse axis [m⁴].
        J: torsion constant [m⁴].
        E: Young's modulus [Pa].
        density: (equivalent) density of the structure [kg/m³].
        line_mass: added mass per length, e.g. the pipeline [kg/m].
        lower: lower joint limit [rad].
        upper: upper joint limit [rad].
        height: visual section height [m].
        width: visual section width [m].
        W: elastic section modulus for luffing bending [m³]; ``None`` when not a box.
        W_lateral: elastic section modulus for lateral bending [m³]; ``None`` when not a box.
        f_y: yield strength [Pa]; ``None`` when the spec gives none.
        stations: for a tapered box, ``(at, properties)`` at span fractions (properties
            as :func:`section_properties`); empty for a uniform section, whose A, I, … are
            its own (for a tapered one they are span averages).
        area_at: the stations (their ``at``) that also give the area A (the own
            weight's distribution needs fewer than the stiffnesses).
        com: axial position of the section's own centre of mass [m] (mid-span when
            ``None``).
        cylinder: the cylinder driving its joint; ``None`` for a joint held by a moment.
    """

    name: str
    length: float
    A: float
    I: float  # noqa: E741 — the usual name of a second moment of area
    I_lateral: float
    J: float
    E: float
    density: float
    line_mass: float
    lower: float
    upper: float
    height: float
    width: float
    W: float | None = None
    W_lateral: float | None = None
    f_y: float | None = None
    stations: tuple[tuple[float, dict[str, float]], ...] = ()
    area_at: tuple[float, ...] = ()
    com: float | None = None
    cylinder: CylinderSpec | None = None
    joint_stiffness: float | None = None

    @property
    def mass(self) -> float:
        """Section mass [kg]."""
        return (self.density * self.A + self.line_mass) * self.length


@dataclass(frozen=True)
class BoomSpec:
    """A boom description.

    Attributes:
        name: robot name.
        slew_lower: slewing range [rad].
        slew_upper: slewing range [rad].
        turret_mass: turret mass [kg].
        sections: the sections, base first.
        hose_mass: end hose mass [kg], hung at the end outlet.
        hose_length: end hose length [m] (visual).
        notes: free text written into the URDF as a comment.
        slew_height: height of the luffing pivot above the ground frame [m].
    """

    name: str
    slew_lower: float
    slew_upper: float
    turret_mass: float
    sections: tuple[Section, ...]
    hose_mass: float = 0.0
    hose_length: float = 0.0
    notes: str = ""
    slew_height: float = 0.0


def section_properties(height: float, width: float, web: float, flange: float) -> dict[str, float]:
    """A, I, I_lateral and J of a welded box (module docstring), in [m²] and [m⁴]."""
    h, b, tw, tf = height, width, web, flange
    inner_b, inner_h = b - 2 * tw, h - 2 * tf
    mid_area = (b - tw) * (h - tf)
    I = (b * h**3 - inner_b * inner_h**3) / 12.0  # noqa: E741
    I_lateral = (h * b**3 - inner_h * inner_b**3) / 12.0
    return {
        "A": b * h - inner_b * inner_h,
        "I": I,
        "I_lateral": I_lateral,
        "J": 4.0 * mid_area**2 / (2 * (b - tw) / tf + 2 * (h - tf) / tw),
        "W": I / (h / 2.0),
        "W_lateral": I_lateral / (b / 2.0),
    }


#: How closely the stations make-urdf writes for a tapered box follow the exact box:
#: every property interpolated linearly between them within this fraction of its exact
#: value (checked at 8 points of every interval). The deflection is a weighted average
#: of the compliance along the span, so it is within this much too (well inside 0.1 %).
STATION_TOLERANCE = 5e-4
#: Most stations make-urdf writes on one section.
MAX_STATIONS = 65


def _box_at(dims: dict[str, tuple[float, float]], f: float) -> dict[str, float]:
    """The box properties at span fraction ``f`` of dimensions varying linearly."""
    at = {d: r + (t - r) * f for d, (r, t) in dims.items()}
    return section_properties(at["height"], at["width"], at["web"], at["flange"])


def tapered_stations(
    dims: dict[str, tuple[float, float]],
) -> tuple[tuple[tuple[float, dict[str, float]], ...], tuple[float, ...]]:
    """Equally spaced stations along a tapered box, as few as :data:`STATION_TOLERANCE` allows.

    Args:
        dims: height, width, web and flange [m], each ``(root, tip)``.

    Returns:
        ``(at, properties)`` at each station, at = 0 … 1, and the stations (their
        ``at``) that also give the area A.
    """
    for count in range(2, MAX_STATIONS + 1):
        at = np.linspace(0.0, 1.0, count)
        props = [_box_at(dims, float(f)) for f in at]
        if _interpolation_error(dims, at, props, [k for k in props[0] if k != "A"]) <= (
            STATION_TOLERANCE
        ):
            break
    # The area (the own weight's distribution, nearly linear for thin walls) only at
    # every step-th station, the coarsest that keeps it within the tolerance: fewer
    # corners in the weight are fewer ramp loads to carry (boomkit.sections).
    for step in sorted((d for d in range(1, count) if (count - 1) % d == 0), reverse=True):
        keep = list(range(0, count, step))
        sub = [props[i] for i in keep]
        if _interpolation_error(dims, at[keep], sub, ["A"]) <= STATION_TOLERANCE:
            break
    return tuple((float(f), pr) for f, pr in zip(at, props, strict=True)), tuple(
        float(f) for f in at[keep]
    )


def _interpolation_error(
    dims: dict[str, tuple[float, float]],
    at: np.ndarray,
    props: list[dict[str, float]],
    keys: list[str],
) -> float:
    """The largest relative error of ``keys`` interpolated linearly between stations."""
    worst = 0.0
    for i in range(len(at) - 1):
        for p in np.linspace(0.0, 1.0, 8, endpoint=False)[1:]:
            exact = _box_at(dims, float(at[i] + p * (at[i + 1] - at[i])))
            for key in keys:
                line = props[i][key] + p * (props[i + 1][key] - props[i][key])
                worst = max(worst, abs(line / exact[key] - 1.0))
    return worst


def _box_mass(dims: dict[str, tuple[float, float]]) -> tuple[float, float]:
    """∫₀¹ A df and ∫₀¹ f·A df of a tapered box, exact (A is quadratic in f: Simpson)."""
    a0, am, a1 = (_box_at(dims, f)["A"] for f in (0.0, 0.5, 1.0))
    return (a0 + 4 * am + a1) / 6.0, (4 * 0.5 * am + a1) / 6.0


_TOP_KEYS = {"name", "notes", "slew", "section", "end_hose"}
#: Most sections a spec may have.
MAX_SECTIONS = 50
#: Young's moduli taken [Pa]: wood and plastics to tungsten carbide; what is outside is
#: a unit slip (E = 210, GPa meant).
MIN_MODULUS, MAX_MODULUS = 1e8, 1e12
_NAME = re.compile(r"^[A-Za-z_][A-Za-z0-9_.\-]*$")


def _name(where: str, key: str, value: object) -> str:
    """A URDF name: letters, digits, ``_ . -`` (so that the XML stays well-formed)."""
    if not isinstance(value, str) or not _NAME.match(value):
        raise SpecError(
            where,
            key,
            f"{value!r} is not a name (letters, digits, _ . -, not starting with a digit)",
        )
    return value


_SLEW_KEYS = {"range_deg", "turret_mass", "height"}
_SECTION_KEYS = {
    "name",
    "length",
    "box",
    "properties",
    "material",
    "range_deg",
    "fold",
    "line_mass",
    "cylinder",
    "joint_stiffness",
}
_CYLINDER_KEYS = {"base", "rod", "stiffness"}
_BOX_KEYS = {"height", "width", "web", "flange"}
_PROPS_KEYS = {"A", "I", "I_lateral", "J", "height", "width"}
_MATERIAL_KEYS = {"E", "density", "equivalent_density", "yield_strength"}
_HOSE_KEYS = {"mass", "length"}
#: Default joint ranges by fold direction [deg]: an R-fold section folds back under
#: the one before it, a Z-fold section over it.
FOLD_RANGES = {"R": (-180.0, 0.0), "Z": (0.0, 180.0)}


@dataclass(frozen=True)
class Bound:
    """What values of a spec key a real boom, crane or ladder takes.

    Attributes:
        low: the smallest [unit].
        high: the largest [unit].
        unit: the unit of the spec.
        what: what the value is, for the message.
        slip: the likely slip when the value is above ``high`` (below ``low``, the
            message says to check the unit).
    """

    low: float
    high: float
    unit: str
    what: str
    slip: str


_MM = "millimetres where metres are meant?"
_MM2 = "mm² where m² is meant?"
_MM4 = "mm⁴ where m⁴ is meant?"
#: The plausibility bounds of every number of a spec (by its key below ``section[k]``,
#: or its dotted key for the other tables), in the spec's units. Far outside what any
#: boom, crane or ladder has, so that only a unit slip or a typo leaves them; the one
#: place make-urdf and sweep check a spec's numbers. Young's modulus: MIN/MAX_MODULUS.
BOUNDS = {
    "length": Bound(0.1, 200.0, "m", "section length", _MM),
    "box.height": Bound(0.01, 10.0, "m", "box height", _MM),
    "box.width": Bound(0.01, 10.0, "m", "box width", _MM),
    "box.web": Bound(1e-4, 0.5, "m", "plate thickness", _MM),
    "box.flange": Bound(1e-4, 0.5, "m", "plate thickness", _MM),
    "properties.A": Bound(1e-6, 100.0, "m²", "section area", _MM2),
    "properties.I": Bound(1e-12, 1e3, "m⁴", "second moment of area", _MM4),
    "properties.I_lateral": Bound(1e-12, 1e3, "m⁴", "second moment of area", _MM4),
    "properties.J": Bound(1e-12, 1e3, "m⁴", "torsion constant", _MM4),
    "properties.height": Bound(0.01, 10.0, "m", "section height", _MM),
    "properties.width": Bound(0.01, 10.0, "m", "section width", _MM),
    "material.density": Bound(MIN_DENSITY, 1e5, "kg/m³", "density", "g/m³ where kg/m³ is meant?"),
    "material.equivalent_density": Bound(
        MIN_DENSITY, 1e5, "kg/m³", "equivalent density", "g/m³ where kg/m³ is meant?"
    ),
    # Yield strengths: soft aluminium and wood (tens of MPa) to the strongest steels.
    "material.yield_strength": Bound(1e7, 5e9, "Pa", "yield strength", "a unit slip?"),
    "line_mass": Bound(0.0, 1e4, "kg/m", "line mass", "g/m where kg/m is meant?"),
    "slew.turret_mass": Bound(0.0, 1e7, "kg", "turret mass", "grams where kg are meant?"),
    "end_hose.mass": Bound(0.0, 1e4, "kg", "end hose mass", "grams where kg are meant?"),
    "end_hose.length": Bound(0.0, 100.0, "m", "end hose length", _MM),
    "slew.height": Bound(0.0, 100.0, "m", "luffing pivot height", _MM),
    # Of each coordinate's size: an attachment lies within a section's reach of its joint.
    "cylinder.base": Bound(0.0, 50.0, "m", "cylinder attachment coordinate", _MM),
    "cylinder.rod": Bound(0.0, 50.0, "m", "cylinder attachment coordinate", _MM),
    "cylinder.stiffness": Bound(
        1e4, 1e12, "N/m", "cylinder stiffness", "a typo? (an oil column is 1e6–1e9 N/m)"
    ),
    "joint_stiffness": Bound(
        1e4, 1e13, "N·m/rad", "joint stiffness", "a typo? (a boom's joint is 1e6–1e10 N·m/rad)"
    ),
}


def _plausible(path: str, key: str, value: float, bound: str) -> float:
    """``value`` (already a number > 0 or ≥ 0) if within its :data:`BOUNDS`, or a SpecError."""
    b = BOUNDS[bound]
    if b.low <= value <= b.high:
        return value
    hint = b.slip if value > b.high else "a unit slip?"
    raise SpecError(
        path,
        key,
        f"{b.what} {value:g} {b.unit} is beyond any boom's: {hint} "
        f"give {b.low:g}–{b.high:g} {b.unit}",
    )


def numeric_keys(data: dict) -> list[str]:
    """The dotted keys of a spec dict that hold one number (``--vary`` takes these).

    Sections count from 1. A section's ``box`` keys only if it has a box (and its
    ``properties`` keys only if it has properties); ``material.density`` or
    ``material.equivalent_density``, not the one its material excludes.
    """
    keys = ["slew.turret_mass", "slew.height", "end_hose.mass", "end_hose.length"]
    sections = data.get("section")
    for k, raw in enumerate(sections if isinstance(sections, list) else [], start=1):
        raw = raw if isinstance(raw, dict) else {}
        material = raw.get("material")
        material = material if isinstance(material, dict) else {}
        rho = [
            r
            for r in ("density", "equivalent_density")
            if not ({"density", "equivalent_density"} - {r}) & set(material)
        ]
        tables = [("box", _BOX_KEYS)] if "box" in raw else []
        tables += [("properties", _PROPS_KEYS)] if "properties" in raw else []
        keys += [f"section.{k}.length", f"section.{k}.line_mass", f"section.{k}.material.E"]
        keys += [f"section.{k}.material.{r}" for r in rho]
        keys += [f"section.{k}.material.yield_strength"] if "yield_strength" in material else []
        keys += [f"section.{k}.{t}.{d}" for t, names in tables for d in sorted(names)]
        if isinstance(raw.get("cylinder"), dict):
            keys.append(f"section.{k}.cylinder.stiffness")
        keys += [f"section.{k}.joint_stiffness"] if "joint_stiffness" in raw else []
    return keys


def _check_keys(path: str, where: str, table: object, allowed: set[str]) -> dict:
    if not isinstance(table, dict):
        raise SpecError(path, where, f"must be a table with keys {', '.join(sorted(allowed))}")
    unknown = sorted(set(table) - allowed)
    if unknown:
        key = f"{where}.{unknown[0]}" if where else unknown[0]
        raise SpecError(path, key, f"unknown key; valid keys are {', '.join(sorted(allowed))}")
    return table


def _positive(path: str, key: str, value: object, allow_zero: bool = False) -> float:
    if isinstance(value, bool) or not isinstance(value, int | float):
        raise SpecError(path, key, f"must be a number, got {value!r}")
    if not math.isfinite(value) or value < 0 or (value == 0 and not allow_zero):
        raise SpecError(path, key, f"must be {'≥' if allow_zero else '>'} 0, got {value!r}")
    return float(value)


def _range(path: str, key: str, value: object) -> tuple[float, float]:
    if (
        not isinstance(value, list)
        or len(value) != 2
        or not all(isinstance(v, int | float) and not isinstance(v, bool) for v in value)
    ):
        raise SpecError(path, key, f"must be [lower, upper] in degrees, got {value!r}")
    lower, upper = float(value[0]), float(value[1])
    if not lower < upper:
        raise SpecError(path, key, f"lower {lower:g} must be below upper {upper:g}")
    return math.radians(lower), math.radians(upper)


def read_spec(path: str | Path) -> BoomSpec:
    """Read and validate a boom spec TOML file.

    Raises:
        SpecError: naming the key that is missing, unknown or invalid.
    """
    path = arguments.path(path, "path", "read_spec")
    return spec_from_data(read_spec_data(path), str(path))


def read_spec_data(path: str | Path) -> dict:
    """The TOML of a boom spec as a dict, unchecked (see :func:`spec_from_data`).

    Raises:
        SpecError: the file cannot be read or is not TOML.
    """
    where = str(path)
    try:
        data = tomllib.loads(read_text(path, "a boom spec (TOML)"))
    except BoomkitError as exc:
        raise SpecError(where, "", str(exc).split(": ", 1)[-1]) from None
    except tomllib.TOMLDecodeError as exc:
        raise SpecError(where, "", f"not valid TOML ({exc})") from None
    data.setdefault("name", Path(path).stem)
    return data


def spec_from_data(data: dict, where: str) -> BoomSpec:
    """Validate a boom spec given as the dict of its TOML.

    Args:
        data: the spec (as :func:`read_spec_data` reads it).
        where: what to name in errors (the file).

    Raises:
        SpecError: naming the key that is missing, unknown or invalid.
    """
    _check_keys(where, "", data, _TOP_KEYS)
    name = _name(where, "name", data.get("name", "boom"))
    slew = _check_keys(where, "slew", data.get("slew", {}), _SLEW_KEYS)
    slew_lower, slew_upper = _range(where, "slew.range_deg", slew.get("range_deg", [-360, 360]))
    turret = _positive(where, "slew.turret_mass", slew.get("turret_mass", 0.0), allow_zero=True)
    _plausible(where, "slew.turret_mass", turret, "slew.turret_mass")
    pivot = _plausible(
        where,
        "slew.height",
        _positive(where, "slew.height", slew.get("height", 0.0), allow_zero=True),
        "slew.height",
    )
    raw_sections = data.get("section")
    if not isinstance(raw_sections, list) or not raw_sections:
        raise SpecError(where, "section", "give at least one [[section]] table")
    if len(raw_sections) > MAX_SECTIONS:
        raise SpecError(
            where,
            "section",
            f"{len(raw_sections)} sections, more than the {MAX_SECTIONS} taken (a boom has 2–7)",
        )
    sections: list[Section] = []
    for k, raw in enumerate(raw_sections, start=1):
        key = f"section[{k}]"
        _check_keys(where, key, raw, _SECTION_KEYS)
        sec_name = _name(where, f"{key}.name", raw.get("name", f"boom{k}"))
        length = _plausible(
            where, f"{key}.length", _positive(where, f"{key}.length", raw.get("length")), "length"
        )
        material = _check_keys(where, f"{key}.material", raw.get("material", {}), _MATERIAL_KEYS)
        E = _positive(where, f"{key}.material.E", material.get("E", 2.06e11))
        if not MIN_MODULUS <= E <= MAX_MODULUS:
            raise SpecError(
                where,
                f"{key}.material.E",
                f"{E:g} Pa is no structural material's Young's modulus (steel 2.06e11, aluminium "
                f"7e10; taken {MIN_MODULUS:g}–{MAX_MODULUS:g} Pa): GPa or MPa where Pa is meant?",
            )
        if "density" in material and "equivalent_density" in material:
            raise SpecError(
                where, f"{key}.material", "give density or equivalent_density, not both"
            )
        rho_key = "equivalent_density" if "equivalent_density" in material else "density"
        density = _positive(where, f"{key}.material.{rho_key}", material.get(rho_key, 7850.0))
        if density < MIN_DENSITY:
            raise SpecError(
                where,
                f"{key}.material.{rho_key}",
                f"{density:g} kg/m³ is lighter than any boom material (steel 7850, aluminium "
                "2700): g/cm³ or t/m³ where kg/m³ is meant?",
            )
        _plausible(where, f"{key}.material.{rho_key}", density, f"material.{rho_key}")
        if ("box" in raw) == ("properties" in raw):
            raise SpecError(where, key, "give exactly one of box = {...} or properties = {...}")
        stations: tuple[tuple[float, dict[str, float]], ...] = ()
        area_at: tuple[float, ...] = ()
        com = None
        if "box" in raw:
            box = _check_keys(where, f"{key}.box", raw["box"], _BOX_KEYS)
            ends = {d: _box_dimension(where, f"{key}.box.{d}", box.get(d), d) for d in _BOX_ORDER}
            for end, word in ((0, "root"), (1, "tip")):
                for wall, side, plates in (
                    ("web", "width", "webs"),
                    ("flange", "height", "flanges"),
                ):
                    if 2 * ends[wall][end] >= ends[side][end]:
                        tapered = any(ends[d][0] != ends[d][1] for d in (wall, side))
                        raise SpecError(
                            where,
                            f"{key}.box.{wall}",
                            f"two {plates} are as {'wide' if side == 'width' else 'high'} as the "
                            f"section{' at its ' + word if tapered else ''}: the walls must be "
                            f"thinner than half the {side} ({ends[side][end] / 2:g} m)",
                        )
            if all(r == t for r, t in ends.values()):
                props: dict[str, float] = section_properties(*(ends[d][0] for d in _BOX_ORDER))
            else:
                stations, area_at = tapered_stations(ends)
                mean, first = _box_mass(ends)
                # What reads one number (the summary, the mass): span averages.
                props = {
                    p: float(
                        np.trapezoid([st[1][p] for st in stations], [st[0] for st in stations])
                    )
                    for p in stations[0][1]
                }
                props["A"] = mean
                # The box's own centre; the line mass's (mid-span) joins it below.
                com = first / mean * length
            height = (ends["height"][0] + ends["height"][1]) / 2.0
            width = (ends["width"][0] + ends["width"][1]) / 2.0
        else:
            given = _check_keys(where, f"{key}.properties", raw["properties"], _PROPS_KEYS)
            props = {p: _positive(where, f"{key}.properties.{p}", given.get(p)) for p in ("A", "I")}
            props["I_lateral"] = _positive(
                where, f"{key}.properties.I_lateral", given.get("I_lateral", props["I"])
            )
            props["J"] = _positive(
                where, f"{key}.properties.J", given.get("J", props["I"] + props["I_lateral"])
            )
            for p in props:
                _plausible(where, f"{key}.properties.{p}", props[p], f"properties.{p}")
            edge = math.sqrt(props["A"] * 20)
            height = _positive(where, f"{key}.properties.height", given.get("height", edge))
            width = _positive(where, f"{key}.properties.width", given.get("width", 0.7 * edge))
            for d in ("height", "width"):
                if d in given:
                    _plausible(where, f"{key}.properties.{d}", given[d], f"properties.{d}")
        f_y = None
        if "yield_strength" in material:
            f_y = _plausible(
                where,
                f"{key}.material.yield_strength",
                _positive(where, f"{key}.material.yield_strength", material["yield_strength"]),
                "material.yield_strength",
            )
        lower, upper = _joint_range(where, key, raw, k)
        line_mass = _plausible(
            where,
            f"{key}.line_mass",
            _positive(where, f"{key}.line_mass", raw.get("line_mass", 0.0), True),
            "line_mass",
        )
        if com is not None:
            box_mass = density * props["A"] * length
            com = (box_mass * com + line_mass * length * length / 2.0) / (
                box_mass + line_mass * length
            )
        sections.append(
            Section(
                name=sec_name,
                length=length,
                E=E,
                density=density,
                line_mass=line_mass,
                lower=lower,
                upper=upper,
                height=height,
                width=width,
                f_y=f_y,
                stations=stations,
                area_at=area_at,
                com=com,
                cylinder=_cylinder(where, key, raw, sections[-1].length if sections else 0.0),
                joint_stiffness=_joint_stiffness(where, key, raw),
                **props,
            )
        )
    names = [s.name for s in sections]
    if len(set(names)) != len(names):
        raise SpecError(where, "section.name", "two sections share a name")
    hose = _check_keys(where, "end_hose", data.get("end_hose", {}), _HOSE_KEYS)
    return BoomSpec(
        name=name,
        slew_lower=slew_lower,
        slew_upper=slew_upper,
        turret_mass=turret,
        sections=tuple(sections),
        hose_mass=_plausible(
            where,
            "end_hose.mass",
            _positive(where, "end_hose.mass", hose.get("mass", 0.0), True),
            "end_hose.mass",
        ),
        hose_length=_plausible(
            where,
            "end_hose.length",
            _positive(where, "end_hose.length", hose.get("length", 0.0), True),
            "end_hose.length",
        ),
        notes=str(data.get("notes", "")),
        slew_height=pivot,
    )


_BOX_ORDER = ("height", "width", "web", "flange")


def _box_dimension(where: str, key: str, value: object, dim: str) -> tuple[float, float]:
    """A box dimension [m] at the root and the tip: a number, or a ``[root, tip]`` pair."""
    if isinstance(value, list):
        if len(value) != 2:
            raise SpecError(
                where, key, f"must be a number or a [root, tip] pair in metres, got {value!r}"
            )
        root, tip = (_plausible(where, key, _positive(where, key, v), f"box.{dim}") for v in value)
        return root, tip
    one = _plausible(where, key, _positive(where, key, value), f"box.{dim}")
    return one, one


def _cylinder(where: str, key: str, raw: dict, before: float) -> CylinderSpec | None:
    """A section's ``cylinder = { base = [x, z], rod = [x, z], stiffness = K }``, checked.

    Args:
        where: the spec file, for errors.
        key: the section's key (``section[k]``).
        raw: the section's table.
        before: the span of the section before [m] (its joint to this one's); 0 for the
            turret, whose frame is at the luffing pivot.

    Raises:
        SpecError: a key is missing, unknown or implausible, or the attachments
            coincide or give no lever arm about the joint at zero angle.
    """
    if "cylinder" not in raw:
        return None
    table = _check_keys(where, f"{key}.cylinder", raw["cylinder"], _CYLINDER_KEYS)
    points = []
    for end in ("base", "rod"):
        value = table.get(end)
        name = f"{key}.cylinder.{end}"
        if (
            not isinstance(value, list)
            or len(value) != 2
            or not all(isinstance(v, int | float) and not isinstance(v, bool) for v in value)
            or not all(math.isfinite(v) for v in value)
        ):
            raise SpecError(where, name, f"must be [x, z] in metres, got {value!r}")
        for v in value:
            _plausible(where, name, abs(float(v)), f"cylinder.{end}")
        points.append((float(value[0]), float(value[1])))
    stiffness = None
    if "stiffness" in table:
        name = f"{key}.cylinder.stiffness"
        stiffness = _plausible(
            where, name, _positive(where, name, table["stiffness"]), "cylinder.stiffness"
        )
    (bx, bz), (rx, rz) = points
    # At zero joint angle, relative to the joint: the base sits `before` behind it.
    chord = (rx - bx + before, rz - bz)
    length = math.hypot(*chord)
    # dℓ/dθ about the joint axis (−y): d · (−y × r) with r = (rx, rz).
    lever = abs(chord[0] * -rz + chord[1] * rx) / length if length > 1e-6 else 0.0
    if length <= 1e-6 or lever <= 1e-6:
        raise SpecError(
            where,
            f"{key}.cylinder",
            "its base and rod end "
            + ("coincide" if length <= 1e-6 else "line up with the joint (no lever arm)")
            + " at zero joint angle; base on the section before, rod on this one, each "
            "[x along the span from its joint, z across it] in metres",
        )
    return CylinderSpec(base=points[0], rod=points[1], stiffness=stiffness)


def _joint_range(where: str, key: str, raw: dict, k: int) -> tuple[float, float]:
    """A section's joint range [rad]: its ``range_deg``, or its ``fold`` direction's.

    ``fold`` says which way the section folds (``R`` under the section before it, ``Z``
    over it); checked whenever given, and next to a ``range_deg`` the range must let
    the section fold that way.
    """
    fold = raw.get("fold")
    if fold is not None and (not isinstance(fold, str) or fold not in FOLD_RANGES):
        raise SpecError(
            where,
            f"{key}.fold",
            f"must be 'R' (folds under the section before, range -180…0°) or 'Z' (folds over "
            f"it, 0…180°), got {fold!r}",
        )
    if "range_deg" in raw:
        lower, upper = _range(where, f"{key}.range_deg", raw["range_deg"])
        if (fold == "R" and lower >= 0) or (fold == "Z" and upper <= 0):
            raise SpecError(
                where,
                f"{key}.range_deg",
                f"[{math.degrees(lower):g}, {math.degrees(upper):g}] never folds the section "
                f"{'under' if fold == 'R' else 'over'} the one before, as fold = '{fold}' says: "
                f"give a range reaching {'below' if fold == 'R' else 'above'} 0°, or the other "
                "fold",
            )
        return lower, upper
    if fold is None and k == 1:
        return math.radians(-5.0), math.radians(90.0)
    low, high = FOLD_RANGES[fold or "R"]
    return math.radians(low), math.radians(high)


def _inertia(mass: float, length: float, height: float, width: float) -> str:
    # A slender box about its centre: the span dominates the two bending inertias.
    ixx = mass * (height**2 + width**2) / 12.0
    iyy = mass * (length**2 + height**2) / 12.0
    izz = mass * (length**2 + width**2) / 12.0
    return f'<inertia ixx="{ixx:.6g}" ixy="0" ixz="0" iyy="{iyy:.6g}" iyz="0" izz="{izz:.6g}"/>'


def _section_attributes(s: Section, props: dict[str, float], area: bool) -> str:
    """The stiffnesses, area and section moduli of one section as XML attributes."""
    text = (
        f'EI="{s.E * props["I"]:.10g}" EI_lateral="{s.E * props["I_lateral"]:.10g}" '
        f'EA="{s.E * props["A"]:.10g}" GJ="{s.E * G_OVER_E * props["J"]:.10g}"'
    )
    if area:
        text += f' A="{props["A"]:.10g}"'
    if "W" in props:
        text += f' W="{props["W"]:.10g}" W_lateral="{props["W_lateral"]:.10g}"'
    return text


def _beam_lines(s: Section) -> list[str]:
    """A section's ``<beam>``: uniform attributes, or its stations for a tapered box."""
    f_y = "" if s.f_y is None else f' f_y="{s.f_y:.6g}"'
    if not s.stations:
        moduli = ""
        if s.W is not None and s.W_lateral is not None:
            moduli = f' W="{s.W:.6g}" W_lateral="{s.W_lateral:.6g}"'
        return [
            f'    <beam EI="{s.E * s.I:.6g}" EI_lateral="{s.E * s.I_lateral:.6g}" '
            f'EA="{s.E * s.A:.6g}" GJ="{s.E * G_OVER_E * s.J:.6g}" A="{s.A:.6g}"{moduli}{f_y}/>'
        ]
    return [
        f"    <beam{f_y}>",
        *(
            f'      <station at="{at:.10g}" {_section_attributes(s, props, at in s.area_at)}/>'
            for at, props in s.stations
        ),
        "    </beam>",
    ]


def urdf_text(spec: BoomSpec) -> str:
    """The URDF of a boom spec."""
    notes = spec.notes.replace("--", "- -")
    lines = [
        '<?xml version="1.0"?>',
        f"<!-- Generated by boomkit make-urdf. {notes} -->",
        f'<robot name="{spec.name}">',
        '  <material name="boom_yellow"><color rgba="0.95 0.75 0.1 1"/></material>',
        '  <material name="dark_grey"><color rgba="0.3 0.3 0.3 1"/></material>',
        '  <link name="base_link"/>',
        '  <joint name="slew" type="revolute">',
        '    <parent link="base_link"/><child link="turret"/>',
        f'    <origin xyz="0 0 {spec.slew_height:.6g}"/><axis xyz="0 0 1"/>',
        f'    <limit lower="{spec.slew_lower:.10f}" upper="{spec.slew_upper:.10f}" '
        'effort="1e7" velocity="0.5"/>',
        "  </joint>",
        '  <link name="turret">',
    ]
    if spec.turret_mass > 0:
        m = spec.turret_mass
        lines.append(
            f'    <inertial><origin xyz="0 0 -0.8"/><mass value="{m:.6g}"/>'
            f"{_inertia(m, 1.6, 1.6, 1.6)}</inertial>"
        )
    lines += [
        '    <visual><origin xyz="0 0 -0.8"/><geometry><cylinder radius="0.8" length="1.6"/>'
        '</geometry><material name="dark_grey"/></visual>',
        "  </link>",
    ]
    parent, offset = "turret", 0.0
    for k, s in enumerate(spec.sections, start=1):
        m = s.mass
        com = s.length / 2 if s.com is None else s.com
        lines += [
            f'  <joint name="j{k}" type="revolute">',
            f'    <parent link="{parent}"/><child link="{s.name}"/>',
            f'    <origin xyz="{offset:.6g} 0 0"/><axis xyz="0 -1 0"/>',
            f'    <limit lower="{s.lower:.10f}" upper="{s.upper:.10f}" '
            'effort="1e7" velocity="0.2"/>',
            "  </joint>",
            f'  <link name="{s.name}">',
            f'    <inertial><origin xyz="{com:.6g} 0 0"/><mass value="{m:.6g}"/>'
            f"{_inertia(m, s.length, s.height, s.width)}</inertial>",
            f'    <visual><origin xyz="{s.length / 2:.6g} 0 0"/><geometry>'
            f'<box size="{s.length:.6g} {s.width:.6g} {s.height:.6g}"/></geometry>'
            '<material name="boom_yellow"/></visual>',
            *_beam_lines(s),
            "  </link>",
        ]
        parent, offset = s.name, s.length
    last = spec.sections[-1]
    lines += [
        '  <joint name="end_outlet_joint" type="fixed">',
        f'    <parent link="{parent}"/><child link="end_outlet"/>',
        f'    <origin xyz="{last.length:.6g} 0 0"/>',
        "  </joint>",
        '  <link name="end_outlet">',
    ]
    if spec.hose_mass > 0:
        # The hose hangs from the outlet: its weight acts at the outlet itself.
        lines.append(
            f'    <inertial><origin xyz="0 0 0"/><mass value="{spec.hose_mass:.6g}"/>'
            f'<inertia ixx="1e-3" ixy="0" ixz="0" iyy="1e-3" iyz="0" izz="1e-3"/></inertial>'
        )
    lines += ["  </link>", *_cylinder_lines(spec), "</robot>", ""]
    return "\n".join(lines)


def _joint_stiffness(where: str, key: str, raw: dict) -> float | None:
    """A section's ``joint_stiffness = k`` [N·m/rad] (its joint gives by τ/k), checked.

    For a joint driven through a linkage, which ``cylinder`` (a cylinder pinned straight
    between the two sections) cannot describe: the oil column's stiffness over the
    linkage's lever arm squared.

    Raises:
        SpecError: not a positive, plausible number, or given beside a ``cylinder``
            (whose ``stiffness`` is its compliance).
    """
    if "joint_stiffness" not in raw:
        return None
    name = f"{key}.joint_stiffness"
    if "cylinder" in raw:
        raise SpecError(
            where,
            name,
            "give a cylinder's compliance as cylinder.stiffness [N/m], not beside it",
        )
    return _plausible(
        where, name, _positive(where, name, raw["joint_stiffness"]), "joint_stiffness"
    )


def _cylinder_lines(spec: BoomSpec) -> list[str]:
    """The ``<cylinder>`` and ``<compliance>`` elements of a spec's sections.

    Cylinder attachments are in each link's frame: (x, 0, z).
    """
    out = []
    for k, s in enumerate(spec.sections, start=1):
        if s.joint_stiffness is not None:
            out.append(f'  <compliance joint="j{k}" k="{s.joint_stiffness:.6g}"/>')
        c = s.cylinder
        if c is None:
            continue
        stiffness = "" if c.stiffness is None else f' stiffness="{c.stiffness:.6g}"'
        out.append(
            f'  <cylinder joint="j{k}" parent_xyz="{c.base[0]:.6g} 0 {c.base[1]:.6g}" '
            f'child_xyz="{c.rod[0]:.6g} 0 {c.rod[1]:.6g}"{stiffness}/>'
        )
    return out


def write_urdf(
    spec: BoomSpec, out: str | Path, check: Callable[[Boom], object] | None = None
) -> Boom:
    """Write a spec's URDF once it loads back (Pinocchio and yourdfpy) and passes ``check``.

    Everything is checked on a scratch copy first: a URDF that is refused never
    replaces the file at ``out`` (:func:`boomkit.files.write_checked`).

    Args:
        spec: the boom spec.
        out: the URDF file to write.
        check: what else the loaded boom must pass (raises to refuse it).

    Returns:
        The boom, loaded from ``out``.

    Raises:
        ArgumentError: ``spec`` is no :class:`BoomSpec`, or ``out`` no path.
    """
    if not isinstance(spec, BoomSpec):
        raise ArgumentError(
            "spec", spec, "a BoomSpec (what boomkit.read_spec(path) returns)", "make_urdf"
        )
    out = arguments.path(out, "out", "make_urdf")

    def passes(path: Path) -> None:
        boom = load(path)
        if len(boom.flex_links) != len(spec.sections):
            raise BoomkitError(
                f"{path}: wrote {len(spec.sections)} sections, loaded {len(boom.flex_links)}"
            )
        check_with_yourdfpy(path)
        if check is not None:
            check(boom)

    write_checked(out, urdf_text(spec), passes, "the URDF")
    return load(out)


def check_with_yourdfpy(path: Path) -> None:
    """Load a URDF with yourdfpy, an independent parser, and let it validate the tree.

    Raises:
        BoomkitError: yourdfpy cannot read it, or finds it invalid.
    """
    import yourdfpy  # only make-urdf needs it: half a second to import

    try:
        urdf = yourdfpy.URDF.load(
            str(path),
            build_scene_graph=False,
            build_collision_scene_graph=False,
            load_meshes=False,
            load_collision_meshes=False,
        )
        valid = urdf.validate()
    except Exception as exc:  # yourdfpy raises whatever its parser does
        raise BoomkitError(f"{path}: yourdfpy cannot read the URDF written ({exc})") from None
    if not valid:
        raise BoomkitError(f"{path}: yourdfpy finds the URDF written invalid")
