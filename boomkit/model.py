"""Loading a boom: URDF → Pinocchio model, URDF tree and beam properties.

The kinematic and inertial model is Pinocchio's, built from the URDF as it is; the
URDF tree (links, joints, link inertials) comes from yourdfpy; the ``<beam>``
elements, which both of them ignore, are read from the XML here, or from a TOML
side file for URDFs that cannot be edited.
"""

from __future__ import annotations

import math
import tomllib
import xml.etree.ElementTree as ET
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pinocchio as pin
import yourdfpy

from boomkit.errors import (
    BeamPropertyError,
    FrameNotFound,
    LinkNotFound,
    LoadError,
    SideFileError,
    URDFError,
)

__all__ = ["BeamSpec", "FlexLink", "Load", "BoomModel", "load_model", "BEAM_KEYS"]

#: Keys accepted in a ``<beam>`` element and in a side-file table.
BEAM_KEYS = ("EI", "EI_lateral", "EA", "GJ", "A", "side_area", "tip")

#: Spans shorter than this are refused: a link whose joints coincide cannot bend.
MIN_SPAN = 1e-6  # [m]


@dataclass(frozen=True)
class BeamSpec:
    """Beam properties of one flexible link, as written in the URDF or side file.

    Attributes:
        EI: bending stiffness about the axis of the joint carrying the link (luffing
            plane) in [N·m²].
        EI_lateral: bending stiffness about the other transverse axis in [N·m²].
        EA: axial stiffness in [N]; ``inf`` when not given (inextensible).
        GJ: torsional stiffness in [N·m²]; ``inf`` when not given.
        A: cross-section area in [m²], needed by a density load case; ``None`` if absent.
        side_area: area the link shows to a lateral wind in [m²]; from its visual box when
            ``None``.
        tip: name of the frame where the span ends, ``None`` for the child joint.
        source: where the properties were read from (for messages).
    """

    EI: float
    EI_lateral: float
    EA: float = math.inf
    GJ: float = math.inf
    A: float | None = None
    side_area: float | None = None
    tip: str | None = None
    source: str = ""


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
class Load:
    """A load case.

    Attributes:
        density: equivalent density of every flexible link in [kg/m³], replacing its
            URDF mass by density × A × L; ``None`` keeps the URDF masses.
        payload: point mass hung at the endpoint frame in [kg].
        line_mass: mass added uniformly along every flexible link in [kg/m] (e.g. the
            concrete in the pipeline).
        wind_pressure: dynamic wind pressure in [Pa] on every flexible link's side area,
            acting along ``wind_direction``.
        wind_direction: the wind's direction in the base frame (normalised), (3,).
        tip_force: a force at the endpoint frame, base frame, in [N], (3,).
    """

    density: float | None = None
    payload: float = 0.0
    line_mass: float = 0.0
    wind_pressure: float = 0.0
    wind_direction: tuple[float, float, float] = (0.0, 1.0, 0.0)
    tip_force: tuple[float, float, float] = (0.0, 0.0, 0.0)

    def __post_init__(self) -> None:
        if self.density is not None and not (math.isfinite(self.density) and self.density > 0):
            raise LoadError(f"density must be a positive number in kg/m³, got {self.density!r}")
        if not (math.isfinite(self.payload) and self.payload >= 0):
            raise LoadError(f"payload must be a mass ≥ 0 in kg, got {self.payload!r}")
        if not (math.isfinite(self.line_mass) and self.line_mass >= 0):
            raise LoadError(f"line mass must be ≥ 0 in kg/m, got {self.line_mass!r}")
        if not (math.isfinite(self.wind_pressure) and self.wind_pressure >= 0):
            raise LoadError(f"wind pressure must be ≥ 0 in Pa, got {self.wind_pressure!r}")
        direction = tuple(float(v) for v in self.wind_direction)
        norm = math.sqrt(sum(v * v for v in direction)) if len(direction) == 3 else 0.0
        if not (math.isfinite(norm) and norm > 0):
            raise LoadError(
                f"wind direction must be a non-zero 3-vector, got {self.wind_direction!r}"
            )
        object.__setattr__(self, "wind_direction", tuple(v / norm for v in direction))
        tip = tuple(float(v) for v in self.tip_force)
        if len(tip) != 3 or not all(math.isfinite(v) for v in tip):
            raise LoadError(f"tip force must be a finite 3-vector in N, got {self.tip_force!r}")
        object.__setattr__(self, "tip_force", tip)

    @property
    def external(self) -> bool:
        """Whether the case has loads other than weights (wind, tip force)."""
        return self.wind_pressure > 0 or any(self.tip_force)


@dataclass(frozen=True)
class BoomModel:
    """Everything static about a loaded URDF.

    Attributes:
        path: the URDF file.
        model: the Pinocchio model, as built from the URDF.
        urdf: the yourdfpy robot (tree and inertials).
        flex_links: the links that bend, in Pinocchio joint order.
        joint_names: names of the joints of q, one value each.
        joint_axes: unit axis of each joint of q in its own frame, (nv, 3).
        lower: lower joint limits in [rad] or [m], (nv,).
        upper: upper joint limits, (nv,).
        default_frame: the endpoint frame used when none is named.
    """

    path: Path
    model: pin.Model
    urdf: yourdfpy.URDF
    flex_links: tuple[FlexLink, ...]
    joint_names: tuple[str, ...]
    joint_axes: np.ndarray
    lower: np.ndarray
    upper: np.ndarray
    default_frame: str

    @property
    def link_names(self) -> list[str]:
        """All URDF link names, in file order."""
        return [link.name for link in self.urdf.robot.links]

    @property
    def frame_names(self) -> list[str]:
        """All Pinocchio frame names."""
        return [f.name for f in self.model.frames]

    def frame_id(self, name: str) -> int:
        """Pinocchio id of the frame ``name``; raises :class:`FrameNotFound`."""
        for i, f in enumerate(self.model.frames):
            if f.name == name and f.type in (pin.BODY, pin.OP_FRAME, pin.FIXED_JOINT):
                return i
        for i, f in enumerate(self.model.frames):
            if f.name == name:
                return i
        raise FrameNotFound(name, self.frame_names)


def _float_attr(link: str, key: str, text: str, source: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise BeamPropertyError(
            link, f"{key}='{text}' is not a number (expected a value in SI units)", source
        ) from None
    # "inf" is an explicit rigid direction (calibration writes it for a link it finds
    # rigid); an area must be finite.
    if math.isnan(value) or value <= 0 or (key in ("A", "side_area") and math.isinf(value)):
        unit = {"EI": "N·m²", "EI_lateral": "N·m²", "GJ": "N·m²", "EA": "N"}.get(key, "m²")
        raise BeamPropertyError(link, f"{key}={text} must be a positive number in {unit}", source)
    return value


def _beam_spec(link: str, attrs: dict[str, object], source: str) -> BeamSpec:
    unknown = sorted(set(attrs) - set(BEAM_KEYS))
    if unknown:
        raise BeamPropertyError(
            link,
            f"unknown key(s) {', '.join(unknown)}; valid keys are {', '.join(BEAM_KEYS)}",
            source,
        )
    if "EI" not in attrs:
        raise BeamPropertyError(link, "EI is missing (bending stiffness in N·m²)", source)
    values: dict[str, float] = {}
    for key in ("EI", "EI_lateral", "EA", "GJ", "A", "side_area"):
        if key in attrs:
            raw = attrs[key]
            if isinstance(raw, bool) or not isinstance(raw, int | float | str):
                raise BeamPropertyError(link, f"{key}={raw!r} is not a number", source)
            values[key] = _float_attr(link, key, str(raw), source)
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
    )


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
        specs[name] = _beam_spec(name, dict(beams[0].attrib), str(path))
    return specs


def read_side_file(path: Path) -> dict[str, BeamSpec]:
    """Beam properties from a TOML side file: one ``[link_name]`` table per link."""
    try:
        text = Path(path).read_text()
    except OSError as exc:
        raise SideFileError(str(path), f"cannot read beam side file ({exc.strerror})") from None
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
        specs[name] = _beam_spec(name, table, str(path))
    return specs


def _inertia_of(link: yourdfpy.Link) -> pin.Inertia:
    """A URDF link's inertia about its own frame origin, as Pinocchio holds it."""
    inertial = link.inertial
    if inertial is None or inertial.mass is None:
        return pin.Inertia.Zero()
    origin = np.eye(4) if inertial.origin is None else np.asarray(inertial.origin)
    rot = origin[:3, :3]
    inertia = np.zeros((3, 3)) if inertial.inertia is None else np.asarray(inertial.inertia)
    return pin.Inertia(float(inertial.mass), origin[:3, 3].copy(), rot @ inertia @ rot.T)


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


def visual_section(link: yourdfpy.Link, jRb: np.ndarray) -> tuple[float, float] | None:
    """Extents [m] along beam y and z of a link's first visual box or cylinder."""
    for visual in link.visuals or []:
        geom = visual.geometry
        rot = np.eye(3) if visual.origin is None else np.asarray(visual.origin)[:3, :3]
        if geom.box is not None:
            half = np.asarray(geom.box.size, dtype=float) / 2.0
            extent = [2 * float(np.sum(np.abs(jRb[:, k] @ rot) * half)) for k in (1, 2)]
            return extent[0], extent[1]
        if geom.cylinder is not None:
            return 2 * float(geom.cylinder.radius), 2 * float(geom.cylinder.radius)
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
    path = Path(path)
    if not path.is_file():
        raise URDFError(str(path), "no such file (expected a URDF robot description)")
    try:
        root = ET.parse(path).getroot()
    except ET.ParseError as exc:
        raise URDFError(str(path), f"malformed XML ({exc})") from None
    except OSError as exc:
        raise URDFError(str(path), f"cannot read ({exc.strerror})") from None
    if root.tag != "robot":
        raise URDFError(str(path), f"root element is <{root.tag}>, expected <robot>")
    specs = read_beam_elements(path, root)
    try:
        urdf = yourdfpy.URDF.load(
            str(path),
            build_scene_graph=False,
            build_collision_scene_graph=False,
            load_meshes=False,
            load_collision_meshes=False,
        )
        model = pin.buildModelFromUrdf(str(path))
    except Exception as exc:  # both parsers raise a variety of types for bad URDFs
        raise URDFError(str(path), f"not a valid URDF ({type(exc).__name__}: {exc})") from None

    link_map = urdf.link_map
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

    joint_map = {jt.name: jt for jt in urdf.robot.joints}
    joint_names = tuple(model.names[1:])
    axes = []
    for name in joint_names:
        ax = joint_map[name].axis
        ax = np.array([1.0, 0.0, 0.0]) if ax is None else np.asarray(ax, dtype=float)
        axes.append(ax / np.linalg.norm(ax))
    joint_axes = np.array(axes).reshape(-1, 3)
    lower = np.empty(model.nv)
    upper = np.empty(model.nv)
    for k, name in enumerate(joint_names):
        jt = joint_map[name]
        if jt.type == "continuous" or jt.limit is None:
            lower[k], upper[k] = -math.inf, math.inf
        else:
            lower[k] = -math.inf if jt.limit.lower is None else float(jt.limit.lower)
            upper[k] = math.inf if jt.limit.upper is None else float(jt.limit.upper)

    children_of: dict[str, list[yourdfpy.Joint]] = {}
    for jt in urdf.robot.joints:
        children_of.setdefault(jt.parent, []).append(jt)

    flex = []
    frames_by_name = {f.name: f for f in model.frames}
    for name, spec in specs.items():
        if name not in link_map:
            raise LinkNotFound(name, list(link_map), source=spec.source)
        body = next((f for f in model.frames if f.name == name and f.type == pin.BODY), None)
        joint_id = 0 if body is None else body.parentJoint
        if joint_id == 0 or not body.placement.isIdentity(1e-12):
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
            points = [
                (np.asarray(jt.origin)[:3, 3] if jt.origin is not None else np.zeros(3), jt.name)
                for jt in kids
            ]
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
        inertia = _inertia_of(link_map[name])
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

    return BoomModel(
        path=path,
        model=model,
        urdf=urdf,
        flex_links=tuple(flex),
        joint_names=joint_names,
        joint_axes=joint_axes,
        lower=lower,
        upper=upper,
        default_frame=default_frame,
    )


def _point_in_joint(model: pin.Model, frame: pin.Frame, joint_id: int) -> np.ndarray | None:
    """Origin of ``frame`` in the frame of ``joint_id`` if the frame rides on that joint."""
    if frame.parentJoint == joint_id:
        return np.array(frame.placement.translation)
    if frame.type == pin.JOINT and model.parents[frame.parentJoint] == joint_id:
        return np.array(model.jointPlacements[frame.parentJoint].translation)
    return None
