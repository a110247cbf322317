"""Loading a boom: URDF → Pinocchio model, URDF tree and beam properties.

The kinematic and inertial model is Pinocchio's, built from the URDF as it is; the
URDF tree (links with their inertials and first visual, joints with their types,
origins and axes) and the ``<beam>`` elements, which Pinocchio ignores, are read from
the same XML here (a few dozen lines, where yourdfpy would cost half a second of
imports on every command), or the beams from a TOML side file for URDFs that cannot
be edited.
"""

from __future__ import annotations

import contextlib
import math
import os
import sys
import warnings
import xml.etree.ElementTree as ET
from collections.abc import Iterator
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pinocchio as pin

from boomkit import arguments
from boomkit.errors import (
    BeamPropertyError,
    BoomkitError,
    FrameNotFound,
    LinkNotFound,
    SideFileError,
    URDFError,
)
from boomkit.files import check_input_file, read_text
from boomkit.loads import MIN_DENSITY, Load
from boomkit.numbers import decimal

__all__ = [
    "BEAM_KEYS",
    "STATION_KEYS",
    "BeamSpec",
    "BoomModel",
    "Compliance",
    "Cylinder",
    "FlexLink",
    "Station",
    "Load",
    "MIN_DENSITY",
    "UrdfJoint",
    "UrdfLink",
    "load_model",
]

#: Keys accepted in a ``<beam>`` element and in a side-file table (``stations`` in a
#: side file is a list of station tables; in a URDF they are ``<station>`` children).
BEAM_KEYS = ("EI", "EI_lateral", "EA", "GJ", "A", "W", "W_lateral", "f_y", "side_area", "tip")
#: Section properties a ``<station>`` may give, each varying linearly between the
#: stations that give it.
STATION_KEYS = ("EI", "EI_lateral", "EA", "GJ", "A", "W", "W_lateral")
#: The unit of every beam property, for messages.
UNITS = {
    "EI": "N·m²",
    "EI_lateral": "N·m²",
    "GJ": "N·m²",
    "EA": "N",
    "A": "m²",
    "side_area": "m²",
    "W": "m³",
    "W_lateral": "m³",
    "f_y": "Pa",
}

#: Moving joints taken in one URDF.
MAX_JOINTS = 100
#: Links and joints taken in one URDF: a boom has tens; a tree of thousands is the wrong
#: file, and Pinocchio's parser recurses into a crash on tens of thousands.
MAX_ELEMENTS = 4000
#: Beam properties below this are refused as no number a beam has (and a subnormal
#: 1e-320 would overflow every deflection) [SI].
MIN_PROPERTY = 1e-12
#: Spans shorter than this are refused: a link whose joints coincide cannot bend.
MIN_SPAN = 1e-6  # [m]


@dataclass(frozen=True)
class Station:
    """Section properties at one point of a span (a ``<station>`` of a ``<beam>``).

    Attributes:
        at: where, as a fraction of the span from the joint, in [0, 1].
        values: the properties it gives, ``(key, value)`` pairs in SI units (keys from
            :data:`STATION_KEYS`).
    """

    at: float
    values: tuple[tuple[str, float], ...]

    def get(self, key: str) -> float | None:
        """The value of ``key`` here, ``None`` when this station does not give it."""
        return dict(self.values).get(key)


@dataclass(frozen=True)
class BeamSpec:
    """Beam properties of one flexible link, as written in the URDF or side file.

    A property given by stations varies linearly between them (and is held at the
    first and last station's value beyond them); :meth:`profile` gives it. The uniform
    attribute of a property a station gives is the span average of its profile, for
    what reads one number (messages, bounds, probes).

    Attributes:
        EI: bending stiffness about the axis of the joint carrying the link (luffing
            plane) in [N·m²].
        EI_lateral: bending stiffness about the other transverse axis in [N·m²].
        EA: axial stiffness in [N]; ``inf`` when not given (inextensible).
        GJ: torsional stiffness in [N·m²]; ``inf`` when not given.
        A: cross-section area in [m²], needed by a density load case; ``None`` if absent.
        W: elastic section modulus for bending in the luffing plane (about the axis of
            ``EI``) in [m³]; ``None`` if absent.
        W_lateral: section modulus for lateral bending (about the axis of
            ``EI_lateral``) in [m³]; ``None`` if absent.
        f_y: yield strength of the material in [Pa]; ``None`` if absent.
        side_area: area the link shows to a lateral wind in [m²]; from its visual box when
            ``None``.
        tip: name of the frame where the span ends, ``None`` for the child joint.
        source: where the properties were read from (for messages).
        stations: the sections along the span, by increasing ``at``; empty for a
            uniform beam.
    """

    EI: float
    EI_lateral: float
    EA: float = math.inf
    GJ: float = math.inf
    A: float | None = None
    side_area: float | None = None
    tip: str | None = None
    source: str = ""
    W: float | None = None
    W_lateral: float | None = None
    f_y: float | None = None
    stations: tuple[Station, ...] = ()

    def __getstate__(self) -> dict[str, object]:
        """The fields, for pickling (a Dask worker's copy): not the caches (``_profiles``, …)."""
        return {k: v for k, v in self.__dict__.items() if not k.startswith("_")}

    def uniform_value(self, key: str) -> float | None:
        """The ``<beam>`` attribute ``key`` itself (``None`` when absent)."""
        return getattr(self, key)

    def profile(self, key: str) -> tuple[np.ndarray, np.ndarray] | None:
        """The stations that give ``key``: their fractions and values, or ``None``.

        ``None`` means the property is uniform (its attribute, which may be ``None``).
        The arrays are read-only: worked out once per spec and key, since the stress of
        every pose reads them (for a tapered link that had cost more than its physics).
        """
        cache: dict[str, tuple[np.ndarray, np.ndarray] | None] | None
        cache = self.__dict__.get("_profiles")
        if cache is None:
            cache = {}
            object.__setattr__(self, "_profiles", cache)  # frozen: a cache, not a field
        if key not in cache:
            points = [(s.at, v) for s in self.stations if (v := s.get(key)) is not None]
            prof = None
            if points:
                arr = np.array(points, dtype=float)
                prof = arr[:, 0].copy(), arr[:, 1].copy()
                for a in prof:
                    a.setflags(write=False)
            cache[key] = prof
        return cache[key]

    def tapered(self, key: str) -> bool:
        """Whether ``key`` varies along the span (two or more stations give it)."""
        prof = self.profile(key)
        return prof is not None and prof[0].size > 1

    def value_at(self, key: str, fractions: object) -> np.ndarray:
        """``key`` at span fractions ``fractions`` (any shape), piecewise linear.

        Raises:
            ValueError: the property is given neither uniformly nor by a station.
        """
        f = np.asarray(fractions, dtype=float)
        prof = self.profile(key)
        if prof is None:
            value = self.uniform_value(key)
            if value is None:
                raise ValueError(f"beam property {key} is not given")
            return np.full(f.shape, float(value))
        at, values = prof
        return np.interp(f, at, values)


@dataclass(frozen=True)
class FlexLink:
    """A link that bends: its beam properties and its span in the joint frame.

    Attributes:
        name: URDF link name.
        joint_id: index of the Pinocchio joint that carries the link.
        joint_name: that joint's name.
        spec: beam properties.
        length: span length L from the joint origin to the tip point in [m].
        jRb: (3, 3) rotation whose columns are the beam axes x (along the span),
            y (luffing deflection) and z (lateral deflection) in the joint frame.
        joint_axis: unit joint axis in the joint frame, (3,).
        tip_name: the joint or frame the span ends at.
        mass: the link's own URDF mass in [kg].
        com: the link's own centre of mass in the joint frame in [m], (3,).
        inertia: the link's own inertia about its joint origin (Pinocchio), for load cases.
        section: the link's section extents along beam y and z in [m] (from its visual
            box or cylinder), or ``None`` when it has no such visual.
        telescopic: Pinocchio id of the prismatic child joint the span ends at, whose
            current origin sets the span at each pose; ``None`` for a fixed span.
    """

    name: str
    joint_id: int
    joint_name: str
    spec: BeamSpec
    length: float
    jRb: np.ndarray
    joint_axis: np.ndarray
    tip_name: str
    mass: float
    com: np.ndarray
    inertia: pin.Inertia = field(repr=False)
    section: tuple[float, float] | None = None
    telescopic: int | None = None

    @property
    def axis(self) -> np.ndarray:
        """Unit vector along the span in the joint frame, (3,)."""
        return self.jRb[:, 0]

    @property
    def side_area(self) -> float | None:
        """Area shown to a wind along the joint axis [m²]: given, or span × section height."""
        if self.spec.side_area is not None:
            return self.spec.side_area
        return None if self.section is None else self.length * self.section[0]


@dataclass(frozen=True)
class Cylinder:
    """A hydraulic cylinder that drives a revolute joint (``<cylinder>`` in ``<robot>``).

    The joint's holding torque is carried by the cylinder's axial force; the pin carries
    no moment about the joint axis.

    Attributes:
        joint: the driven joint's name.
        joint_id: its Pinocchio id.
        parent_joint: Pinocchio id of the joint whose frame ``parent_point`` is in (the
            joint before: the driven joint's parent; 0 for the base).
        parent_point: the cylinder's base attachment, in that joint's frame [m], (3,).
        child_point: its rod attachment, in the driven joint's frame [m], (3,).
        stiffness: axial stiffness [N/m]; ``inf`` for a rigid cylinder.
        parent_link: the URDF link the base is attached to (for messages).
        child_link: the URDF link the rod is attached to.
    """

    joint: str
    joint_id: int
    parent_joint: int
    parent_point: np.ndarray
    child_point: np.ndarray
    stiffness: float = math.inf
    parent_link: str = ""
    child_link: str = ""


@dataclass(frozen=True)
class Compliance:
    """A joint that gives under its torque (``<compliance joint="J" k="…"/>``).

    Attributes:
        joint: the joint's name.
        joint_id: its Pinocchio id.
        k: rotational stiffness [N·m/rad] (or [N/m] for a prismatic joint).
    """

    joint: str
    joint_id: int
    k: float


@dataclass(frozen=True)
class BoomModel:
    """Everything static about a loaded URDF.

    Attributes:
        path: the URDF file.
        name: the robot's name in the URDF.
        model: the Pinocchio model, as built from the URDF.
        links: the URDF links by name, in file order.
        joints: the URDF joints by name, in file order.
        flex_links: the links that bend, in Pinocchio joint order.
        joint_names: names of the joints of q, one value each.
        joint_types: URDF type of each joint of q (``revolute``, ``continuous``,
            ``prismatic``).
        joint_axes: unit axis of each joint of q in its own frame, (nv, 3).
        lower: lower joint limits in [rad] or [m], (nv,).
        upper: upper joint limits, (nv,).
        default_frame: the endpoint frame used when none is named.
        cylinders: the cylinders driving joints, in joint order.
        compliances: the compliant joints, in joint order.
    """

    path: Path
    name: str
    model: pin.Model
    links: dict[str, UrdfLink]
    joints: dict[str, UrdfJoint]
    flex_links: tuple[FlexLink, ...]
    joint_names: tuple[str, ...]
    joint_types: tuple[str, ...]
    joint_axes: np.ndarray
    lower: np.ndarray
    upper: np.ndarray
    default_frame: str
    cylinders: tuple[Cylinder, ...] = ()
    compliances: tuple[Compliance, ...] = ()

    @property
    def link_names(self) -> list[str]:
        """All URDF link names, in file order."""
        return list(self.links)

    @property
    def prismatic(self) -> np.ndarray:
        """Which joints of q are prismatic (lengths, not angles), (nv,) bool."""
        return np.array([t == "prismatic" for t in self.joint_types], dtype=bool)

    def link_mass(self, name: str) -> float:
        """URDF mass of link ``name`` in [kg] (0 when it has no inertial)."""
        return self.links[name].mass

    @property
    def frame_names(self) -> list[str]:
        """All Pinocchio frame names."""
        return [f.name for f in self.model.frames]

    def frame_id(self, name: str) -> int:
        """Pinocchio id of the frame ``name``; raises :class:`FrameNotFound`."""
        cache = self.__dict__.setdefault("_frame_ids", {})
        if name not in cache:
            cache[name] = self._find_frame(name)
        return cache[name]

    def _find_frame(self, name: str) -> int:
        for i, f in enumerate(self.model.frames):
            if f.name == name and f.type in (pin.BODY, pin.OP_FRAME, pin.FIXED_JOINT):
                return i
        for i, f in enumerate(self.model.frames):
            if f.name == name:
                return i
        raise FrameNotFound(name, self.frame_names)


def _float_attr(link: str, key: str, text: str, source: str, where: str = "") -> float:
    try:
        value = decimal(text)
    except ValueError:
        raise BeamPropertyError(
            link, f"{where}{key}={text!r} is not a number (expected a value in SI units)", source
        ) from None
    # "inf" is an explicit rigid direction (calibration writes it for a link it finds
    # rigid); an area must be finite.
    if (
        math.isnan(value)
        or value < MIN_PROPERTY
        or (key in ("A", "side_area", "W", "W_lateral", "f_y") and math.isinf(value))
    ):
        unit = UNITS.get(key, "m²")
        floor = f" of at least {MIN_PROPERTY:g}" if 0 < value < MIN_PROPERTY else ""
        finite = " finite" if math.isinf(value) else ""
        raise BeamPropertyError(
            link, f"{where}{key}={text} must be a positive{finite} number{floor} in {unit}", source
        )
    return value


def _numbers(
    link: str, attrs: dict[str, object], keys: tuple[str, ...], source: str, where: str = ""
) -> dict[str, float]:
    values: dict[str, float] = {}
    for key in keys:
        if key in attrs:
            raw = attrs[key]
            if isinstance(raw, bool) or not isinstance(raw, int | float | str):
                raise BeamPropertyError(link, f"{where}{key}={raw!r} is not a number", source)
            values[key] = _float_attr(link, key, str(raw), source, where)
    return values


def _station(link: str, attrs: dict[str, object], source: str) -> Station:
    """One ``<station at="F" …/>`` (or a side file's station table)."""
    unknown = sorted(set(attrs) - {"at", *STATION_KEYS})
    if unknown:
        raise BeamPropertyError(
            link,
            f"<station> has unknown key(s) {', '.join(unknown)}; valid keys are at, "
            f"{', '.join(STATION_KEYS)}",
            source,
        )
    raw = attrs.get("at")
    try:
        at = decimal(str(raw)) if raw is not None and not isinstance(raw, bool) else math.nan
    except ValueError:
        at = math.nan
    if not 0.0 <= at <= 1.0:
        raise BeamPropertyError(
            link,
            f"<station at={raw!r}>: 'at' must be a fraction of the span from 0 (the joint) "
            "to 1 (the tip)",
            source,
        )
    values = _numbers(link, attrs, STATION_KEYS, source, f"<station at={at:g}> ")
    if not values:
        raise BeamPropertyError(
            link,
            f"<station at={at:g}> gives no property; give one or more of {', '.join(STATION_KEYS)}",
            source,
        )
    return Station(at=at, values=tuple(values.items()))


def _beam_spec(
    link: str,
    attrs: dict[str, object],
    source: str,
    stations: list[dict[str, object]] | None = None,
) -> BeamSpec:
    unknown = sorted(set(attrs) - set(BEAM_KEYS))
    if unknown:
        raise BeamPropertyError(
            link,
            f"unknown key(s) {', '.join(unknown)}; valid keys are {', '.join(BEAM_KEYS)}",
            source,
        )
    found = sorted((_station(link, st, source) for st in (stations or [])), key=lambda st: st.at)
    for a, b in zip(found, found[1:], strict=False):
        if a.at == b.at:
            raise BeamPropertyError(
                link, f"two <station> elements at {a.at:g}; give each fraction once", source
            )
    values = _numbers(
        link,
        attrs,
        ("EI", "EI_lateral", "EA", "GJ", "A", "W", "W_lateral", "f_y", "side_area"),
        source,
    )
    spec = BeamSpec(EI=1.0, EI_lateral=1.0, stations=tuple(found), source=source)
    for key in ("EI", "EI_lateral", "EA", "GJ"):
        prof = spec.profile(key)
        if prof is not None and np.isinf(prof[1]).any() and not np.isinf(prof[1]).all():
            raise BeamPropertyError(
                link,
                f"stations give {key} both as inf (rigid) and as numbers; a property is "
                "rigid all along the span or nowhere",
                source,
            )
    # What only stations give: the span average of its profile as the uniform value.
    for key in STATION_KEYS:
        if spec.profile(key) is not None:
            values[key] = _span_average(spec, key)
    if "EI" not in values:
        raise BeamPropertyError(link, "EI is missing (bending stiffness in N·m²)", source)
    if "EI_lateral" not in values and spec.profile("EI") is not None:
        # The lateral stiffness follows the luffing one where it is not given.
        found = [
            Station(st.at, (*st.values, ("EI_lateral", v)))
            if (v := st.get("EI")) is not None and st.get("EI_lateral") is None
            else st
            for st in found
        ]
    tip = attrs.get("tip")
    if tip is not None and (not isinstance(tip, str) or not tip):
        raise BeamPropertyError(link, f"tip={tip!r} must be a frame name", source)
    return BeamSpec(
        EI=values["EI"],
        EI_lateral=values.get("EI_lateral", values["EI"]),
        EA=values.get("EA", math.inf),
        GJ=values.get("GJ", math.inf),
        A=values.get("A"),
        side_area=values.get("side_area"),
        tip=tip,
        source=source,
        W=values.get("W"),
        W_lateral=values.get("W_lateral"),
        f_y=values.get("f_y"),
        stations=tuple(found),
    )


def _span_average(spec: BeamSpec, key: str) -> float:
    """The mean over the span of a property's piecewise-linear profile."""
    prof = spec.profile(key)
    assert prof is not None
    at, values = prof
    f = np.concatenate([[0.0], at, [1.0]])
    v = np.concatenate([[values[0]], values, [values[-1]]])
    return float(np.sum((f[1:] - f[:-1]) * (v[1:] + v[:-1]) / 2.0))


def read_beam_elements(path: Path, root: ET.Element) -> dict[str, BeamSpec]:
    """The ``<beam>`` children of the URDF's ``<link>`` elements, by link name."""
    specs: dict[str, BeamSpec] = {}
    for link in root.iter("link"):
        beams = link.findall("beam")
        if not beams:
            continue
        name = link.get("name", "")
        if len(beams) > 1:
            raise BeamPropertyError(name, "more than one <beam> element", str(path))
        unknown = sorted({e.tag for e in beams[0]} - {"station"})
        if unknown:
            raise BeamPropertyError(
                name,
                f"<beam> has child element(s) <{'>, <'.join(unknown)}>; only <station> is taken",
                str(path),
            )
        stations: list[dict[str, object]] = [dict(e.attrib) for e in beams[0].findall("station")]
        specs[name] = _beam_spec(name, dict(beams[0].attrib), str(path), stations)
    return specs


def read_side_file(path: Path) -> dict[str, BeamSpec]:
    """Beam properties from a TOML side file: one ``[link_name]`` table per link."""
    try:
        text = read_text(path, "a beam side file (TOML)")
    except BoomkitError as exc:
        raise SideFileError(str(path), str(exc).split(": ", 1)[-1]) from None
    import tomllib  # here: only a side file needs it, and it takes milliseconds to import

    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise SideFileError(str(path), f"not valid TOML ({exc})") from None
    specs = {}
    for name, table in data.items():
        if not isinstance(table, dict):
            raise SideFileError(
                str(path), f"'{name}' must be a table [{name}] with keys {', '.join(BEAM_KEYS)}"
            )
        table = dict(table)
        stations = table.pop("stations", [])
        if not (isinstance(stations, list) and all(isinstance(t, dict) for t in stations)):
            raise SideFileError(
                str(path),
                f"'{name}.stations' must be a list of tables "
                "(stations = [{ at = 0.0, EI = … }, …])",
            )
        specs[name] = _beam_spec(name, table, str(path), stations)
    return specs


@dataclass(frozen=True)
class UrdfVisual:
    """A link's visual shape, as far as boomkit draws or measures it.

    Attributes:
        kind: ``box``, ``cylinder``, ``sphere`` or ``mesh``.
        size: box edges, (radius, length) of a cylinder, (radius,) of a sphere, or the
            mesh scale, in [m].
        origin: placement of the shape in the link frame, (4, 4).
        filename: the mesh file as written in the URDF (``mesh`` only).
    """

    kind: str
    size: tuple[float, ...]
    origin: np.ndarray
    filename: str = ""


@dataclass(frozen=True)
class UrdfLink:
    """A URDF link: its inertial and visuals.

    Attributes:
        name: link name.
        mass: mass in [kg] (0 without an inertial).
        com: centre of mass in the link frame in [m], (3,).
        inertia: rotational inertia about the centre of mass, link-frame axes [kg·m²], (3, 3).
        visuals: the visual shapes, in file order.
    """

    name: str
    mass: float
    com: np.ndarray
    inertia: np.ndarray
    visuals: tuple[UrdfVisual, ...] = ()


@dataclass(frozen=True)
class UrdfJoint:
    """A URDF joint.

    Attributes:
        name: joint name.
        type: ``revolute``, ``continuous``, ``prismatic``, ``fixed``, …
        parent: parent link name.
        child: child link name.
        origin: placement of the child link frame in the parent's, (4, 4).
        axis: unit axis in the joint frame, (3,).
        lower: lower limit in [rad] or [m] (``-inf`` when absent).
        upper: upper limit (``inf`` when absent).
    """

    name: str
    type: str
    parent: str
    child: str
    origin: np.ndarray
    axis: np.ndarray
    lower: float = -math.inf
    upper: float = math.inf


def _floats(path: Path, element: ET.Element | None, key: str, count: int, default: str) -> tuple:
    text = default if element is None else element.get(key, default)
    try:
        values = tuple(decimal(v) for v in text.split())
    except ValueError:
        values = ()
    if len(values) != count or not all(math.isfinite(v) for v in values):
        raise URDFError(
            str(path),
            f"<{element.tag if element is not None else '?'} {key}={text!r}>: expected "
            f"{count} finite number(s)",
        )
    return values


def _origin(path: Path, element: ET.Element | None) -> np.ndarray:
    out = np.eye(4)
    if element is None:
        return out
    out[:3, 3] = _floats(path, element, "xyz", 3, "0 0 0")
    out[:3, :3] = pin.rpy.rpyToMatrix(*_floats(path, element, "rpy", 3, "0 0 0"))
    return out


@contextlib.contextmanager
def _quiet_stderr() -> Iterator[None]:
    """Silence what C++ libraries print on file descriptor 2 (urdfdom's "Error" lines)."""
    sys.stderr.flush()
    saved = os.dup(2)
    try:
        with open(os.devnull, "w") as null:  # noqa: PTH123 (a file descriptor is wanted)
            os.dup2(null.fileno(), 2)
            yield
    finally:
        os.dup2(saved, 2)
        os.close(saved)


JOINT_TYPES = ("revolute", "continuous", "prismatic", "fixed", "floating", "planar")


def _check_tree(path: Path, links: dict[str, UrdfLink], joints: dict[str, UrdfJoint]) -> None:
    """Say which element is wrong where a parser would only say "not a valid URDF"."""

    def listed(names: list[str]) -> str:
        shown = ", ".join(names[:8])
        return shown + (f" and {len(names) - 8} more" if len(names) > 8 else "")

    if not links:
        raise URDFError(str(path), "no <link> element; a robot needs at least one link")
    children: dict[str, str] = {}
    for joint in joints.values():
        if joint.type not in JOINT_TYPES:
            raise URDFError(
                str(path),
                f"joint '{joint.name}' has type '{joint.type}'; valid types are "
                f"{', '.join(JOINT_TYPES)}",
            )
        for role, link in (("parent", joint.parent), ("child", joint.child)):
            if link not in links:
                raise URDFError(
                    str(path),
                    f"joint '{joint.name}': {role} link '{link}' is not a link of the URDF "
                    f"(links: {listed(list(links))})",
                )
        if joint.child in children:
            raise URDFError(
                str(path),
                f"link '{joint.child}' is the child of two joints, '{children[joint.child]}' and "
                f"'{joint.name}'; a URDF is a tree",
            )
        children[joint.child] = joint.name
    roots = [name for name in links if name not in children]
    if len(roots) != 1:
        raise URDFError(
            str(path),
            f"{len(roots)} links are no joint's child ({listed(roots)}); a URDF is a tree "
            "with one root link"
            if roots
            else "every link is a joint's child: the joints form a loop",
        )
    below: dict[str, list[str]] = {}
    for joint in joints.values():
        below.setdefault(joint.parent, []).append(joint.child)
    reached, todo = set(roots), list(roots)
    while todo:
        for child in below.get(todo.pop(), []):
            if child not in reached:
                reached.add(child)
                todo.append(child)
    stray = [name for name in links if name not in reached]
    if stray:
        raise URDFError(
            str(path),
            f"link(s) {listed(stray)} cannot be reached from the root '{roots[0]}': the joints "
            "form a loop",
        )


def _check_inertial(path: Path, link: str, mass: float, inertia: np.ndarray) -> None:
    """Refuse what no body has: a negative mass, or impossible principal moments.

    Moments must be non-negative and keep the triangle inequality (each at most the sum
    of the other two); rotational inertia needs a mass.
    """
    where = f"link '{link}': <inertial>"
    if mass < 0:
        raise URDFError(str(path), f"{where} has mass {mass:g} kg; a mass must be ≥ 0")
    moments = np.linalg.eigvalsh(inertia)
    scale = max(float(np.abs(moments).max()), 1e-300)
    if moments.min() < -1e-9 * scale:
        raise URDFError(
            str(path),
            f"{where} has a negative principal moment of inertia ({moments.min():.4g} kg·m²); "
            "give a positive semi-definite inertia",
        )
    a, b, c = moments
    if c > a + b + 1e-9 * scale:
        raise URDFError(
            str(path),
            f"{where}: principal moments {a:.4g}, {b:.4g}, {c:.4g} kg·m² break the triangle "
            "inequality (the largest must not exceed the sum of the other two)",
        )
    if mass == 0 and scale > 1e-12:
        raise URDFError(
            str(path), f"{where} has rotational inertia but no mass; give its mass in kg"
        )


def _read_link(path: Path, element: ET.Element) -> UrdfLink:
    name = element.get("name", "")
    mass, com, inertia = 0.0, np.zeros(3), np.zeros((3, 3))
    inertial = element.find("inertial")
    if inertial is not None:
        origin = _origin(path, inertial.find("origin"))
        mass = _floats(path, inertial.find("mass"), "value", 1, "0")[0]
        tensor = inertial.find("inertia")
        keys = ("ixx", "ixy", "ixz", "iyy", "iyz", "izz")
        v = [0.0 if tensor is None else _floats(path, tensor, k, 1, "0")[0] for k in keys]
        local = np.array([[v[0], v[1], v[2]], [v[1], v[3], v[4]], [v[2], v[4], v[5]]])
        _check_inertial(path, name, mass, local)
        com = origin[:3, 3].copy()
        inertia = origin[:3, :3] @ local @ origin[:3, :3].T
    visuals = []
    for visual in element.findall("visual"):
        geometry = visual.find("geometry")
        shape = None if geometry is None or len(geometry) == 0 else geometry[0]
        if shape is None:
            continue
        origin = _origin(path, visual.find("origin"))
        if shape.tag == "box":
            visuals.append(UrdfVisual("box", _floats(path, shape, "size", 3, ""), origin))
        elif shape.tag == "cylinder":
            size = (
                _floats(path, shape, "radius", 1, "")[0],
                _floats(path, shape, "length", 1, "")[0],
            )
            visuals.append(UrdfVisual("cylinder", size, origin))
        elif shape.tag == "sphere":
            visuals.append(UrdfVisual("sphere", _floats(path, shape, "radius", 1, ""), origin))
        elif shape.tag == "mesh":
            scale = _floats(path, shape, "scale", 3, "1 1 1")
            visuals.append(UrdfVisual("mesh", scale, origin, shape.get("filename", "")))
    return UrdfLink(name, mass, com, inertia, tuple(visuals))


def _read_joint(path: Path, element: ET.Element) -> UrdfJoint:
    name = element.get("name", "")
    parent, child = element.find("parent"), element.find("child")
    axis = np.array(_floats(path, element.find("axis"), "xyz", 3, "1 0 0"))
    norm = float(np.linalg.norm(axis))
    kind = element.get("type", "")
    if norm == 0 and kind not in ("fixed", "floating"):
        raise URDFError(str(path), f"joint '{name}': <axis xyz=\"0 0 0\"> has no direction")
    limit = element.find("limit")
    lower, upper = -math.inf, math.inf
    if limit is not None and kind in ("revolute", "prismatic"):
        if limit.get("lower") is not None:
            lower = _floats(path, limit, "lower", 1, "")[0]
        if limit.get("upper") is not None:
            upper = _floats(path, limit, "upper", 1, "")[0]
    return UrdfJoint(
        name=name,
        type=kind,
        parent="" if parent is None else parent.get("link", ""),
        child="" if child is None else child.get("link", ""),
        origin=_origin(path, element.find("origin")),
        axis=axis / norm if norm else axis,
        lower=lower,
        upper=upper,
    )


def inertia_of(link: UrdfLink) -> pin.Inertia:
    """A URDF link's inertia about its own frame origin, as Pinocchio holds it."""
    return pin.Inertia(link.mass, link.com.copy(), link.inertia.copy())


def _beam_frame(axis_x: np.ndarray, joint_axis: np.ndarray) -> np.ndarray:
    """Beam axes in the joint frame: x along the span, z the joint axis made normal to x."""
    z = joint_axis - np.dot(joint_axis, axis_x) * axis_x
    if np.linalg.norm(z) < 1e-6:
        # Joint axis along the span (e.g. a wrist roll): any normal will do, since the
        # luffing plane is undefined; take the joint-frame axis most normal to the span.
        basis = np.eye(3)
        cand = basis[np.argmin(np.abs(basis @ axis_x))]
        z = cand - np.dot(cand, axis_x) * axis_x
    z = z / np.linalg.norm(z)
    y = np.cross(z, axis_x)
    return np.column_stack([axis_x, y, z])


def visual_section(link: UrdfLink, jRb: np.ndarray) -> tuple[float, float] | None:
    """Extents [m] along beam y and z of a link's first visual box or cylinder."""
    for visual in link.visuals:
        rot = visual.origin[:3, :3]
        if visual.kind == "box":
            half = np.asarray(visual.size, dtype=float) / 2.0
            extent = [2 * float(np.sum(np.abs(jRb[:, k] @ rot) * half)) for k in (1, 2)]
            return extent[0], extent[1]
        if visual.kind == "cylinder":
            return 2 * float(visual.size[0]), 2 * float(visual.size[0])
    return None


def _depth(model: pin.Model, joint_id: int) -> int:
    depth = 0
    while joint_id:
        joint_id = model.parents[joint_id]
        depth += 1
    return depth


def load_model(path: str | Path, beams: str | Path | None = None) -> BoomModel:
    """Load a URDF and its beam properties.

    Args:
        path: URDF file.
        beams: optional TOML side file whose ``[link]`` tables add to or override the
            URDF's ``<beam>`` elements.

    Returns:
        The boom model.

    Raises:
        URDFError: missing or malformed URDF, or joints boomkit cannot handle.
        BeamPropertyError: invalid beam properties.
        SideFileError: unreadable side file.
        LinkNotFound: a side file names a link that does not exist.
    """
    path = arguments.path(path, "path", "boomkit.load")
    beams = arguments.optional_path(beams, "beams", "boomkit.load")
    if not path.exists():
        raise URDFError(str(path), "no such file (expected a URDF robot description)")
    try:
        check_input_file(path, "a URDF")
    except BoomkitError as exc:
        raise URDFError(str(path), str(exc).split(": ", 1)[-1]) from None
    try:
        root = ET.parse(path).getroot()
    except ET.ParseError as exc:
        raise URDFError(str(path), f"malformed XML ({exc})") from None
    except OSError as exc:
        raise URDFError(str(path), f"cannot read ({exc.strerror})") from None
    if root.tag != "robot":
        raise URDFError(str(path), f"root element is <{root.tag}>, expected <robot>")
    movable = sum(1 for e in root.findall("joint") if e.get("type") not in ("fixed", None))
    if movable > MAX_JOINTS:
        raise URDFError(
            str(path),
            f"{movable} moving joints, more than the {MAX_JOINTS} taken (a boom has up to 7, a "
            "legged robot a few dozen); the engine's work grows with the square of their number",
        )
    count = len(root.findall("link")) + len(root.findall("joint"))
    if count > MAX_ELEMENTS:
        raise URDFError(
            str(path),
            f"{count} links and joints, more than the {MAX_ELEMENTS} taken (a boom has tens)",
        )
    specs = read_beam_elements(path, root)
    link_map = {e.get("name", ""): _read_link(path, e) for e in root.findall("link")}
    joint_map = {e.get("name", ""): _read_joint(path, e) for e in root.findall("joint")}
    _check_tree(path, link_map, joint_map)
    mimics = [e.get("name", "") for e in root.findall("joint") if e.find("mimic") is not None]
    if mimics:
        warnings.warn(
            f"{path.name}: joint(s) {', '.join(mimics)} mimic another joint; boomkit takes "
            "every joint of q as independent, so give them the values the coupling implies",
            stacklevel=2,
        )
    try:
        with _quiet_stderr():  # urdfdom prints its own lines before raising
            model = pin.buildModelFromUrdf(str(path))
    except Exception as exc:  # urdfdom raises a variety of types for bad URDFs
        raise URDFError(str(path), f"not a valid URDF ({type(exc).__name__}: {exc})") from None

    if beams is not None:
        for name, spec in read_side_file(Path(beams)).items():
            if name not in link_map:
                raise LinkNotFound(name, list(link_map), source=str(beams))
            specs[name] = spec

    for j in range(1, model.njoints):
        if model.nqs[j] != 1 or model.nvs[j] != 1:
            if model.nvs[j] == 1 and model.nqs[j] == 2:
                continue  # continuous joint: one angle, stored as (cos, sin)
            raise URDFError(
                str(path),
                f"joint '{model.names[j]}' ({model.joints[j].shortname()}) has {model.nvs[j]} "
                "degrees of freedom; boomkit handles revolute, continuous and prismatic joints",
            )

    joint_names = tuple(model.names[1:])
    joint_axes = np.array([joint_map[name].axis for name in joint_names]).reshape(-1, 3)
    joint_types = tuple(joint_map[name].type for name in joint_names)
    lower = np.array([joint_map[name].lower for name in joint_names], dtype=float)
    upper = np.array([joint_map[name].upper for name in joint_names], dtype=float)

    children_of: dict[str, list[UrdfJoint]] = {}
    for jt in joint_map.values():
        children_of.setdefault(jt.parent, []).append(jt)

    flex = []
    frames_by_name = {f.name: f for f in model.frames}
    for name, spec in specs.items():
        if name not in link_map:
            raise LinkNotFound(name, list(link_map), source=spec.source)
        body = next((f for f in model.frames if f.name == name and f.type == pin.BODY), None)
        joint_id = 0 if body is None else body.parentJoint
        if body is None or joint_id == 0 or not body.placement.isIdentity(1e-12):
            raise BeamPropertyError(
                name,
                "the link is not moved by a joint of its own (it is the root, or hangs on a "
                "fixed joint); put the <beam> on the link that a revolute or prismatic joint "
                "moves",
                spec.source,
            )
        if spec.tip is not None:
            if spec.tip not in frames_by_name:
                raise FrameNotFound(spec.tip, list(frames_by_name))
            tip_frame = frames_by_name[spec.tip]
            tip_point = _point_in_joint(model, tip_frame, joint_id)
            if tip_point is None:
                raise BeamPropertyError(
                    name,
                    f"tip frame '{spec.tip}' is not rigidly attached to link '{name}'",
                    spec.source,
                )
            tip_name = spec.tip
        else:
            kids = children_of.get(name, [])
            if not kids:
                raise BeamPropertyError(
                    name,
                    'the link has no child joint, so its span is undefined; give tip="FRAME"',
                    spec.source,
                )
            points = [(jt.origin[:3, 3], jt.name) for jt in kids]
            # Several children (a branch): the span runs to the farthest one.
            tip_point, tip_name = max(points, key=lambda p: float(np.linalg.norm(p[0])))
        length = float(np.linalg.norm(tip_point))
        if length < MIN_SPAN:
            raise BeamPropertyError(
                name,
                f"its span to '{tip_name}' has zero length; "
                'name a distant frame with tip="FRAME"',
                spec.source,
            )
        axis_k = joint_axes[joint_id - 1]
        jRb = _beam_frame(tip_point / length, axis_k)
        telescopic = None
        if tip_name in joint_map and joint_map[tip_name].type == "prismatic":
            telescopic = model.getJointId(tip_name)
        inertia = inertia_of(link_map[name])
        section = visual_section(link_map[name], jRb)
        flex.append(
            FlexLink(
                name=name,
                joint_id=joint_id,
                joint_name=model.names[joint_id],
                spec=spec,
                length=length,
                jRb=jRb,
                joint_axis=axis_k,
                tip_name=tip_name,
                mass=float(inertia.mass),
                com=np.array(inertia.lever),
                inertia=inertia,
                section=section,
                telescopic=telescopic,
            )
        )
    flex.sort(key=lambda f: f.joint_id)
    ids = [f.joint_id for f in flex]
    if len(set(ids)) != len(ids):
        raise BeamPropertyError(flex[0].name, "two flexible links share one joint", str(path))

    leaves = [
        f
        for f in model.frames
        if f.type == pin.BODY and f.name in link_map and not children_of.get(f.name)
    ]
    if leaves:
        best = max(enumerate(leaves), key=lambda kv: (_depth(model, kv[1].parentJoint), kv[0]))[1]
        default_frame = best.name
    else:
        default_frame = model.frames[-1].name

    cylinders, compliances = _read_drives(path, root, model, link_map, joint_map)

    return BoomModel(
        path=path,
        name=root.get("name", ""),
        model=model,
        links=link_map,
        joints=joint_map,
        flex_links=tuple(flex),
        joint_names=joint_names,
        joint_types=joint_types,
        joint_axes=joint_axes,
        lower=lower,
        upper=upper,
        default_frame=default_frame,
        cylinders=cylinders,
        compliances=compliances,
    )


def _drive_joint(
    path: Path, model: pin.Model, joint_map: dict[str, UrdfJoint], tag: str, element: ET.Element
) -> tuple[str, int]:
    """The joint a ``<cylinder>`` or ``<compliance>`` names: its name and Pinocchio id."""
    name = element.get("joint")
    moving = [n for n in model.names[1:]]
    if name is None or name not in joint_map or name not in moving:
        shown = ", ".join(moving)
        raise URDFError(
            str(path),
            f"<{tag} joint={name!r}>: name a moving joint of the URDF ({shown})",
        )
    return name, int(model.getJointId(name))


def _positive(path: Path, tag: str, element: ET.Element, key: str, unit: str) -> float | None:
    text = element.get(key)
    if text is None:
        return None
    try:
        value = decimal(text)
    except ValueError:
        value = math.nan
    if not (value > 0 and math.isfinite(value)):
        raise URDFError(
            str(path),
            f"<{tag} joint={element.get('joint')!r} {key}={text!r}>: {key} must be a positive "
            f"finite number in {unit}",
        )
    return value


def _read_drives(
    path: Path,
    root: ET.Element,
    model: pin.Model,
    link_map: dict[str, UrdfLink],
    joint_map: dict[str, UrdfJoint],
) -> tuple[tuple[Cylinder, ...], tuple[Compliance, ...]]:
    """The ``<cylinder>`` and ``<compliance>`` elements of ``<robot>``.

    Raises:
        URDFError: a drive names no moving joint, a joint has two, a cylinder drives a
            joint that is not revolute, or its attachments coincide or give no lever arm.
    """
    driven: dict[int, str] = {}
    cylinders, compliances = [], []
    for element in root.findall("cylinder"):
        name, j = _drive_joint(path, model, joint_map, "cylinder", element)
        joint = joint_map[name]
        if joint.type not in ("revolute", "continuous"):
            raise URDFError(
                str(path),
                f"<cylinder joint='{name}'>: the joint is {joint.type}; a cylinder drives a "
                "revolute joint",
            )
        if j in driven:
            raise URDFError(str(path), f"joint '{name}' has two drives (<{driven[j]}> twice)")
        driven[j] = "cylinder"
        for key, what in (("parent_xyz", "parent"), ("child_xyz", "child")):
            if element.get(key) is None:
                raise URDFError(
                    str(path),
                    f"<cylinder joint='{name}'>: {key} is missing (its attachment in the "
                    f"{what} link's frame: x y z in metres)",
                )
        parent_point = np.array(_floats(path, element, "parent_xyz", 3, ""))
        child_point = np.array(_floats(path, element, "child_xyz", 3, ""))
        stiffness = _positive(path, "cylinder", element, "stiffness", "N/m")
        parent_j = int(model.parents[j])
        # The parent link's frame may sit anywhere on its joint (a fixed joint between):
        # the attachment is re-expressed in the joint's frame.
        body = next(
            (f for f in model.frames if f.name == joint.parent and f.type == pin.BODY), None
        )
        placement = np.eye(4) if body is None else body.placement.homogeneous
        base = placement[:3, :3] @ parent_point + placement[:3, 3]
        # Rod end in the joint frame: the child link's frame is the joint frame.
        rod_in_parent = model.jointPlacements[j].homogeneous
        rod = rod_in_parent[:3, :3] @ child_point + rod_in_parent[:3, 3]
        length = float(np.linalg.norm(rod - base))
        axis = rod_in_parent[:3, :3] @ joint.axis
        # The lever arm of the cylinder's force about the joint axis, dℓ/dθ: a rod end
        # off the axis is not enough (the cylinder may point through the joint).
        lever = abs(
            float(np.cross(axis, rod - rod_in_parent[:3, 3]) @ (rod - base)) / max(length, MIN_SPAN)
        )
        if length < MIN_SPAN or lever < MIN_SPAN:
            raise URDFError(
                str(path),
                f"<cylinder joint='{name}'>: its attachments "
                + ("coincide" if length < MIN_SPAN else "give no lever arm about the joint")
                + " at zero joint angle; give parent_xyz in the parent link's frame and "
                "child_xyz in the child link's, apart",
            )
        cylinders.append(
            Cylinder(
                joint=name,
                joint_id=j,
                parent_joint=parent_j,
                parent_point=base,
                child_point=child_point,
                stiffness=math.inf if stiffness is None else stiffness,
                parent_link=joint.parent,
                child_link=joint.child,
            )
        )
    for element in root.findall("compliance"):
        name, j = _drive_joint(path, model, joint_map, "compliance", element)
        if j in driven:
            raise URDFError(
                str(path),
                f"joint '{name}' has a <compliance> and a <{driven[j]}>; a cylinder's "
                "compliance is its stiffness",
            )
        driven[j] = "compliance"
        k = _positive(path, "compliance", element, "k", "N·m/rad")
        if k is None:
            raise URDFError(
                str(path), f"<compliance joint='{name}'>: k is missing (stiffness in N·m/rad)"
            )
        compliances.append(Compliance(joint=name, joint_id=j, k=k))
    return (
        tuple(sorted(cylinders, key=lambda c: c.joint_id)),
        tuple(sorted(compliances, key=lambda c: c.joint_id)),
    )


def _point_in_joint(model: pin.Model, frame: pin.Frame, joint_id: int) -> np.ndarray | None:
    """Origin of ``frame`` in the frame of ``joint_id`` if the frame rides on that joint."""
    if frame.parentJoint == joint_id:
        return np.array(frame.placement.translation)
    if frame.type == pin.JOINT and model.parents[frame.parentJoint] == joint_id:
        return np.array(model.jointPlacements[frame.parentJoint].translation)
    return None
