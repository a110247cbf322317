"""Results of the engine: one pose (:class:`PoseState`), many (:class:`BatchState`).

Small frozen dataclasses that check their shapes and say where their numbers stop being
accurate; :mod:`boomkit.deflection` computes them.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from functools import cached_property

import numpy as np

from boomkit import _kernels
from boomkit.beam import BeamStiffness, CantileverLoad
from boomkit.link_loads import LinkLoads
from boomkit.model import Load
from boomkit.theories import DEFAULT_THEORY, THEORIES

__all__ = [
    "DEFAULT_THEORY",
    "IMPLAUSIBLE_FRACTION",
    "IMPLAUSIBLE_ROTATION",
    "implausible_poses",
    "measures",
    "LINEAR_EULER_LIMIT",
    "LINEAR_FRACTION_LIMIT",
    "SECOND_ORDER_ROTATION_LIMIT",
    "THEORIES",
    "BatchState",
    "CompliantJoint",
    "CylinderState",
    "LinkDeflection",
    "PoseState",
]

# THEORIES (the names of the registered theories, a live view) and DEFAULT_THEORY come
# from boomkit.theories.
#: Where each theory stops being accurate, from the sweep against the corotational FE in
#: the README: linear statics err by up to about 1.5 × deviation / the boom's length
#: (the flexible spans added up; 1 % at 0.7 % of it in raised poses) …
LINEAR_FRACTION_LIMIT = 0.01
#: … and by about the compression over the Euler load of a link (its beam-column
#: effect: 9.9 % at 0.1 of it, a tip-loaded column against the corotational FE), so
#: beyond this fraction …
LINEAR_EULER_LIMIT = 0.1
#: … second order by under 0.1 % while every link's own tip rotation stays under
#: 0.07 rad (0.52 % at 0.14 rad) [rad] …
SECOND_ORDER_ROTATION_LIMIT = 0.07
#: … and past a deviation of a quarter of the boom's length, or a link's own tip rotation of
#: 0.3 rad, a unit slip is likelier than a boom: such poses are refused unless asked for.
IMPLAUSIBLE_FRACTION = 0.25
IMPLAUSIBLE_ROTATION = 0.3


def check_shapes(result: object, shapes: dict[str, tuple[int, ...]]) -> None:
    """Raise ``ValueError`` unless each named field of a result has its shape.

    Args:
        result: a results dataclass.
        shapes: field name: the shape it must have.
    """
    for name, shape in shapes.items():
        got = np.shape(getattr(result, name))
        if got != shape:
            raise ValueError(f"{type(result).__name__}.{name} has shape {got}, expected {shape}")


def _trusted(cls: type, fields: dict[str, object]) -> object:
    """An instance of a frozen results dataclass from fields the engine has made.

    The constructor's checks are for results a user builds; the engine's arrays have
    their shapes by construction, and the checks cost more than one pose's physics.
    Fields not given take their defaults.
    """
    defaults = _DEFAULTS.get(cls)
    if defaults is None:
        given = dataclasses.fields(cls)
        defaults = {f.name: f.default for f in given if f.default is not dataclasses.MISSING}
        _DEFAULTS[cls] = defaults
    out: object = object.__new__(cls)
    out.__dict__.update(defaults)
    out.__dict__.update(fields)  # frozen: not through __setattr__
    return out


_DEFAULTS: dict[type, dict[str, object]] = {}


def measures(
    endpoint_rigid: np.ndarray,
    endpoint_deflected: np.ndarray,
    tip_rotation_vector: np.ndarray,
    spans: np.ndarray,
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """What the refusal of implausible poses and the warnings read: one kernel call.

    Args:
        endpoint_rigid: rigid endpoints [m], (n, 3).
        endpoint_deflected: deflected endpoints [m], (n, 3).
        tip_rotation_vector: the flexible links' own tip rotation vectors [rad], (n, l, 3).
        spans: their spans [m], (n, l).

    Returns:
        The deviations |deflected − rigid| [m], the largest own tip rotations [rad] (0
        without links) and the boom lengths (the spans added up; infinite without
        links) [m], (n,) each; and the poses whose deflection is far beyond any boom,
        (n,) bool: a deviation beyond :data:`IMPLAUSIBLE_FRACTION` of the boom's length
        or a rotation beyond :data:`IMPLAUSIBLE_ROTATION`, or either not finite (the
        rule, written once in ``measures`` of boomkit/_kernels.c).
    """
    n = endpoint_rigid.shape[0]
    deviation, rotation, length = np.empty(n), np.empty(n), np.empty(n)
    beyond = np.empty(n, dtype=bool)
    _kernels.measures(
        np.ascontiguousarray(endpoint_rigid, dtype=float),
        np.ascontiguousarray(endpoint_deflected, dtype=float),
        np.ascontiguousarray(tip_rotation_vector, dtype=float),
        np.ascontiguousarray(spans, dtype=float),
        IMPLAUSIBLE_FRACTION,
        IMPLAUSIBLE_ROTATION,
        deviation,
        rotation,
        length,
        beyond,
    )
    return deviation, rotation, length, beyond


def implausible_poses(
    beyond: np.ndarray, dead_centre: np.ndarray | None, refused: np.ndarray | None
) -> np.ndarray:
    """Poses refused as implausible, (n,) bool: the one rule.

    :meth:`BatchState.implausible` of a state; a solver's answer judged before any
    state of it is made (:meth:`boomkit.deflection.Engine.implausible`) the same way.

    Args:
        beyond: poses whose deflection is far beyond any boom (:func:`measures`).
        dead_centre: poses a cylinder cannot hold, (n,) bool; ``None``: no cylinders.
        refused: poses the theory refused to solve, (n,) bool, or ``None``.

    Returns:
        A new array (``beyond`` itself where there is nothing to add to it).
    """
    out = beyond if dead_centre is None else beyond | dead_centre
    return out if refused is None else out | refused


@dataclass(frozen=True)
class BatchState:
    """Rigid and deflected results of n poses under one load case.

    Attributes:
        q: joint values [rad] ([m] for prismatic joints), (n, nv).
        endpoint_rigid: rigid endpoint, base frame [m], (n, 3).
        endpoint_deflected: deflected endpoint [m], (n, 3).
        rotation_rigid: rigid endpoint frame orientation, (n, 3, 3).
        rotation_deflected: deflected endpoint frame orientation, (n, 3, 3).
        gravity_torque: g(q), the torques [N·m] (forces [N] for prismatic joints) that
            hold the boom against gravity, (n, nv).
        static_torque: the torques that hold it against gravity and the external loads
            (wind, tip force), (n, nv); equal to ``gravity_torque`` without them.
        joint_wrench: wrench each joint transmits to its subtree, in its own frame,
            (force [N], moment [N·m]), (n, njoints − 1, 6).
        oMi_rigid: rigid joint placements (universe first), (n, njoints, 4, 4).
        oMi_deflected: deflected joint placements, (n, njoints, 4, 4).
        loads: each flexible link's cantilever loads.
        spans: each flexible link's current span [m], (n, nlinks).
        tip_displacement: each flexible link's own cantilever tip displacement in its
            beam frame (axial, luffing, lateral) [m], (n, nlinks, 3).
        tip_rotation_vector: its own tip rotation vector, beam frame [rad], (n, nlinks, 3).
        tip_rotation: its own tip rotation about its joint axis [rad], (n, nlinks).
        sensor_rotation: own section rotation vectors at the requested sensor fractions
            of each span, beam frame [rad], (n, nlinks, k); its z part is the luffing
            slope v′.
        oMf_rigid: rigid placements of every frame, (n, nframes, 4, 4), or ``None``
            when not asked for.
        oMf_deflected: the same, deflected.
        iterations: second-order iterations each pose took (0 in linear theory), (n,).
        theory: ``linear`` or ``second-order``.
        refused: poses whose linear answer was already implausible, so that second
            order did not iterate them (their numbers are not an answer), (n,) or ``None``.
        cylinder_force: each cylinder's axial force [N], compression positive, (n, m),
            in the order of :attr:`boomkit.model.BoomModel.cylinders`.
        cylinder_length: its length between its attachments on the bent links [m], (n, m).
        stroke_change: that length less the rigid boom's [m], (n, m).
        joint_turn: how far each joint of q turns (moves) beyond its value as its drive
            gives (a cylinder's stroke, a compliant joint), about its axis [rad] ([m]),
            (n, nv); zero for the others.
        euler_ratio: each flexible link's axial compression over its Euler load as a
            cantilever clamped at its joint (0 in tension), (n, nlinks), or ``None``.
        cylinder_lever: each cylinder's lever arm dℓ/dθ about its joint [m], (n, m).
        cylinder_refusal: why each cylinder cannot hold its pose, (n, m) int8: 0 it
            holds it, 1 at dead centre (no lever arm), 2 out of its reach (it cannot
            give the length its force needs) (:mod:`boomkit.drives`); such a pose's
            numbers are finite placeholders, and it is refused (:attr:`dead_centre`).
        link_names: the flexible links' names, in the order of the link axes.
    """

    q: np.ndarray
    endpoint_rigid: np.ndarray
    endpoint_deflected: np.ndarray
    rotation_rigid: np.ndarray
    rotation_deflected: np.ndarray
    gravity_torque: np.ndarray
    static_torque: np.ndarray
    joint_wrench: np.ndarray
    oMi_rigid: np.ndarray
    oMi_deflected: np.ndarray
    loads: tuple[LinkLoads, ...]
    spans: np.ndarray
    tip_displacement: np.ndarray
    tip_rotation_vector: np.ndarray
    tip_rotation: np.ndarray
    sensor_rotation: np.ndarray
    oMf_rigid: np.ndarray | None = None
    oMf_deflected: np.ndarray | None = None
    iterations: np.ndarray | None = None
    theory: str = "linear"
    refused: np.ndarray | None = None
    cylinder_force: np.ndarray | None = None
    cylinder_length: np.ndarray | None = None
    stroke_change: np.ndarray | None = None
    joint_turn: np.ndarray | None = None
    euler_ratio: np.ndarray | None = None
    cylinder_lever: np.ndarray | None = None
    cylinder_refusal: np.ndarray | None = None
    link_names: tuple[str, ...] = ()

    def __post_init__(self) -> None:
        if self.iterations is None:
            object.__setattr__(self, "iterations", np.zeros(np.shape(self.q)[0], dtype=int))
        n, nv = np.shape(self.q)
        for name in ("cylinder_force", "cylinder_length", "stroke_change", "cylinder_lever"):
            if getattr(self, name) is None:
                object.__setattr__(self, name, np.zeros((n, 0)))
        if self.cylinder_refusal is None:
            object.__setattr__(self, "cylinder_refusal", np.zeros((n, 0), dtype=np.int8))
        if self.joint_turn is None:
            object.__setattr__(self, "joint_turn", np.zeros((n, nv)))
        nl = len(self.loads)
        checks = {
            "endpoint_rigid": (n, 3),
            "endpoint_deflected": (n, 3),
            "rotation_rigid": (n, 3, 3),
            "rotation_deflected": (n, 3, 3),
            "gravity_torque": (n, nv),
            "static_torque": (n, nv),
            "spans": (n, nl),
            "tip_displacement": (n, nl, 3),
            "tip_rotation": (n, nl),
        }
        check_shapes(self, checks)

    @classmethod
    def trusted(cls, **fields: object) -> BatchState:
        """A state of the engine's own arrays, every optional array given: unchecked."""
        return _trusted(cls, fields)  # type: ignore[return-value]

    @property
    def deviation_vector(self) -> np.ndarray:
        """Deflected − rigid endpoint, base frame [m], (n, 3)."""
        return self.endpoint_deflected - self.endpoint_rigid

    # The refusal of implausible poses and the warnings both read these: computed once,
    # all four in one kernel call (a state's arrays are results, not changed after it
    # is made).
    @cached_property
    def _measures(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        return measures(
            self.endpoint_rigid, self.endpoint_deflected, self.tip_rotation_vector, self.spans
        )

    @property
    def deviation(self) -> np.ndarray:
        """|deflected − rigid| endpoint [m], (n,)."""
        return self._measures[0]

    @property
    def slopes(self) -> np.ndarray:
        """Own luffing slopes v′ at the sensor fractions [rad], (n, nlinks, k)."""
        return self.sensor_rotation[..., 2]

    @property
    def boom_length(self) -> np.ndarray:
        """The flexible links' spans added up [m], (n,): the scale deflections are judged by.

        Infinite for a boom with no flexible link (nothing is implausible then).
        """
        return self._measures[2]

    @property
    def largest_rotation(self) -> np.ndarray:
        """Largest own tip rotation of any flexible link [rad], (n,); 0 with none."""
        return self._measures[1]

    @property
    def dead_centre(self) -> np.ndarray:
        """Poses a cylinder cannot hold (dead centre, or out of its reach), (n,) bool.

        Refused whatever the deflection allowed: no force holds the joint there.
        """
        codes = self.cylinder_refusal
        if codes is None or not codes.size:
            return np.zeros(self.q.shape[0], dtype=bool)
        return np.asarray(codes.any(axis=1))

    def implausible(self) -> np.ndarray:
        """Poses whose deflection is far beyond any boom (see IMPLAUSIBLE_FRACTION), (n,).

        Poses a cylinder cannot hold (:attr:`dead_centre`) are among them.
        """
        return implausible_poses(self._measures[3], self.dead_centre, self.refused)

    def inaccurate(self) -> np.ndarray:
        """Poses outside the accuracy of their theory (module constants), (n,) bool."""
        if self.theory == "linear":
            out = self.deviation > LINEAR_FRACTION_LIMIT * self.boom_length
            return out | (self.largest_euler_ratio > LINEAR_EULER_LIMIT)
        return self.largest_rotation > SECOND_ORDER_ROTATION_LIMIT

    @property
    def largest_euler_ratio(self) -> np.ndarray:
        """Largest compression over its Euler load of any flexible link, (n,) (0 unknown)."""
        if self.euler_ratio is None or not self.euler_ratio.size:
            return np.zeros(self.q.shape[0])
        return self.euler_ratio.max(axis=1)

    def warnings(self, i: int) -> tuple[str, ...]:
        """What a user should know about the accuracy of pose ``i``, one line each."""
        out = []
        ratio = float(self.deviation[i] / self.boom_length[i])
        rotation = float(self.largest_rotation[i])
        if self.theory == "linear" and ratio > LINEAR_FRACTION_LIMIT:
            out.append(
                f"the deviation is {100 * ratio:.2g} % of the boom's length: linear statics err "
                f"by up to about {150 * ratio:.2g} % here (against a corotational FE); use "
                "--theory second-order"
            )
        euler = float(self.largest_euler_ratio[i])
        if self.theory == "linear" and euler > LINEAR_EULER_LIMIT:
            assert self.euler_ratio is not None
            name = self.link_names[int(np.argmax(self.euler_ratio[i]))]
            out.append(
                f"link '{name}' is compressed to {euler:.2g} of its Euler load: linear statics "
                f"miss its beam-column effect and err by about {100 * euler:.2g} % here "
                "(against a corotational FE); use --theory second-order"
            )
        if self.theory == "second-order" and rotation > SECOND_ORDER_ROTATION_LIMIT:
            out.append(
                f"a link's own tip turns {rotation:.3g} rad: second-order statics err by more "
                "than 0.1 % beyond 0.07 rad (0.5 % at 0.14 rad, against a corotational FE)"
            )
        return tuple(out)

    def select(self, keep: np.ndarray) -> BatchState:
        """The poses ``keep`` (indices or a mask) of this state."""
        fields = {}
        for name in self.__dataclass_fields__:
            value = getattr(self, name)
            if name == "loads":
                value = tuple(ld.select(keep) for ld in value)
            elif name not in ("theory", "link_names") and value is not None:
                value = value[keep]
            fields[name] = value
        return BatchState.trusted(**fields)


@dataclass(frozen=True)
class LinkDeflection:
    """How one flexible link bends at one pose.

    Attributes:
        name: link name.
        joint: name of the joint carrying the link.
        joint_id: Pinocchio id of that joint.
        length: span length in [m].
        load: the cantilever loads on the link, in its beam frame.
        stiffness: the link's section stiffnesses.
        tip_rigid: tip point of the span in the rigid configuration, base frame [m], (3,).
        tip_deflected: the same point in the deflected configuration [m], (3,).
        elastic_tip_displacement: the link's own cantilever tip displacement (relative
            to the tangent at its joint), in base-frame axes of the rigid link [m], (3,).
        elastic_tip_rotation: the link's own tip rotation vector, base-frame axes [rad], (3,).
        tip_rotation: the link's own tip rotation about its joint axis [rad]; negative
            when the link sags below a joint that luffs up positively.
        max_stress: the largest normal stress over the span, |N|/A + |M|/W +
            |M_lateral|/W_lateral [Pa] (:mod:`boomkit.stress`); ``None`` without ``W``.
        max_stress_at: where it is, from the joint [m]; ``None`` without ``W``.
        utilisation: max_stress / f_y; ``None`` without ``W`` or ``f_y``.
    """

    name: str
    joint: str
    joint_id: int
    length: float
    load: CantileverLoad
    stiffness: BeamStiffness
    tip_rigid: np.ndarray
    tip_deflected: np.ndarray
    elastic_tip_displacement: np.ndarray
    elastic_tip_rotation: np.ndarray
    tip_rotation: float
    max_stress: float | None = None
    max_stress_at: float | None = None
    utilisation: float | None = None

    def __post_init__(self) -> None:
        names = ("tip_rigid", "tip_deflected", "elastic_tip_displacement", "elastic_tip_rotation")
        check_shapes(self, dict.fromkeys(names, (3,)))

    @classmethod
    def trusted(cls, **fields: object) -> LinkDeflection:
        """A link's deflection of the engine's own arrays: unchecked."""
        return _trusted(cls, fields)  # type: ignore[return-value]

    @classmethod
    def of_pose(cls, loads: LinkLoads, i: int, **fields: object) -> LinkDeflection:
        """:meth:`trusted`, its ``load`` pose ``i`` of ``loads``, made when first read.

        A pose's state holds every link's; a control loop or a study of a few poses
        reads none of their loads (each a :class:`CantileverLoad` of a dozen arrays).
        """
        return _trusted(_PoseLinkDeflection, {**fields, "_load_at": (loads, i)})  # type: ignore[return-value]

    @property
    def tip_deflection(self) -> np.ndarray:
        """Tip displacement from its rigid position, base frame, in [m], (3,)."""
        return self.tip_deflected - self.tip_rigid

    def to_dict(self) -> dict[str, object]:
        """The JSON form, SI units."""
        return {
            "name": self.name,
            "joint": self.joint,
            "length": self.length,
            "tip_deflection": self.tip_deflection.tolist(),
            "tip_rotation": self.tip_rotation,
            "elastic_tip_displacement": self.elastic_tip_displacement.tolist(),
            "max_stress": self.max_stress,
            "max_stress_at": self.max_stress_at,
            "utilisation": self.utilisation,
        }


class _LoadAt:
    """:attr:`LinkDeflection.load` of a pose's link: its loads at the pose, when first read."""

    def __get__(self, obj: LinkDeflection | None, owner: type | None = None) -> CantileverLoad:
        if obj is None:
            return self  # type: ignore[return-value]
        loads, i = obj.__dict__["_load_at"]
        value: CantileverLoad = loads.at(i)
        obj.__dict__["load"] = value  # kept: frozen, so not through __setattr__
        return value


class _PoseLinkDeflection(LinkDeflection):
    """A :class:`LinkDeflection` whose load is read from its pose's loads when first asked."""

    load = _LoadAt()  # type: ignore[assignment]

    def __repr__(self) -> str:
        # What it is to its reader: a link's deflection.
        return "LinkDeflection" + LinkDeflection.__repr__(self)[len(type(self).__qualname__) :]

    def __getstate__(self) -> dict[str, object]:
        # Pickled with its load, not the loads of its whole batch.
        state = dict(self.__dict__)
        state["load"] = self.load
        state.pop("_load_at", None)
        return state


@dataclass(frozen=True)
class CylinderState:
    """A cylinder driving a joint, at one pose.

    Attributes:
        joint: the driven joint.
        force: its axial force [N], compression positive.
        length: its length between its attachments on the bent links [m].
        stroke_change: that length less the rigid boom's [m] (negative: shorter).
        joint_turn: the joint's turn about its axis that this gives [rad].
    """

    joint: str
    force: float
    length: float
    stroke_change: float
    joint_turn: float

    def to_dict(self) -> dict[str, object]:
        """The JSON form, SI units."""
        return {
            "joint": self.joint,
            "force": self.force,
            "length": self.length,
            "stroke_change": self.stroke_change,
            "joint_turn": self.joint_turn,
        }


@dataclass(frozen=True)
class CompliantJoint:
    """A compliant joint at one pose.

    Attributes:
        joint: the joint.
        torque: the torque it holds [N·m] ([N] if prismatic).
        joint_turn: its turn about its axis under that torque, −torque/k [rad] ([m]).
    """

    joint: str
    torque: float
    joint_turn: float

    def to_dict(self) -> dict[str, object]:
        """The JSON form, SI units."""
        return {"joint": self.joint, "torque": self.torque, "joint_turn": self.joint_turn}


@dataclass(frozen=True)
class PoseState:
    """Rigid and deflected state of a boom at one pose and load case.

    Attributes:
        q: joint values, one per joint of ``joint_names``, in [rad] ([m] for prismatic).
        joint_names: names of the joints of q.
        frame: the endpoint frame.
        load: the load case.
        endpoint_rigid: endpoint position, rigid kinematics, base frame [m], (3,).
        endpoint_deflected: endpoint position with every link bent, base frame [m], (3,).
        gravity_torque: g(q) [N·m], (nv,).
        static_torque: holding torques against gravity and the external loads (wind,
            tip force) [N·m], (nv,); equal to ``gravity_torque`` without them.
        joint_wrench: wrench through each joint in its own frame, (force [N],
            moment [N·m]), (nv, 6).
        links: the flexible links' deflections.
        oMi_rigid: placement of every Pinocchio joint (universe first), (njoints, 4, 4).
        oMi_deflected: the same in the deflected configuration.
        oMf_rigid: placement of every Pinocchio frame, (nframes, 4, 4).
        oMf_deflected: the same in the deflected configuration.
        theory: ``linear`` or ``second-order``.
        iterations: the second-order iterations (0 in linear theory).
        warnings: where the result leaves the theory's accuracy, one line each.
        cylinders: the cylinders driving joints.
        compliances: the compliant joints.
    """

    q: np.ndarray
    joint_names: tuple[str, ...]
    frame: str
    load: Load
    endpoint_rigid: np.ndarray
    endpoint_deflected: np.ndarray
    gravity_torque: np.ndarray
    static_torque: np.ndarray
    joint_wrench: np.ndarray
    links: tuple[LinkDeflection, ...]
    oMi_rigid: np.ndarray
    oMi_deflected: np.ndarray
    oMf_rigid: np.ndarray
    oMf_deflected: np.ndarray
    theory: str = DEFAULT_THEORY
    iterations: int = 0
    warnings: tuple[str, ...] = ()
    cylinders: tuple[CylinderState, ...] = ()
    compliances: tuple[CompliantJoint, ...] = ()

    def __post_init__(self) -> None:
        n = len(self.joint_names)
        checks = {
            "q": (n,),
            "endpoint_rigid": (3,),
            "endpoint_deflected": (3,),
            "gravity_torque": (n,),
            "static_torque": (n,),
            "joint_wrench": (n, 6),
            "oMi_rigid": (n + 1, 4, 4),
            "oMi_deflected": (n + 1, 4, 4),
            "oMf_deflected": np.shape(self.oMf_rigid),
        }
        check_shapes(self, checks)

    @classmethod
    def trusted(cls, **fields: object) -> PoseState:
        """A pose state of the engine's own arrays: unchecked."""
        return _trusted(cls, fields)  # type: ignore[return-value]

    @property
    def deviation_vector(self) -> np.ndarray:
        """Endpoint displacement, deflected − rigid, base frame, in [m], (3,)."""
        return self.endpoint_deflected - self.endpoint_rigid

    @property
    def deviation(self) -> float:
        """Endpoint deviation |deflected − rigid| in [m]."""
        return float(np.linalg.norm(self.deviation_vector))

    def link(self, name: str) -> LinkDeflection:
        """The deflection of the flexible link ``name``."""
        for item in self.links:
            if item.name == name:
                return item
        raise KeyError(f"no flexible link '{name}'; flexible links: {[x.name for x in self.links]}")

    def to_dict(self) -> dict[str, object]:
        """The JSON form, SI units (m, rad, N·m)."""
        return {
            "q": self.q.tolist(),
            "joints": list(self.joint_names),
            "frame": self.frame,
            "theory": self.theory,
            "iterations": self.iterations,
            "warnings": list(self.warnings),
            "load": self.load.to_dict(),
            "endpoint": {
                "rigid": self.endpoint_rigid.tolist(),
                "deflected": self.endpoint_deflected.tolist(),
            },
            "deviation": self.deviation,
            "deviation_vector": self.deviation_vector.tolist(),
            "gravity_torque": self.gravity_torque.tolist(),
            "static_torque": self.static_torque.tolist(),
            "links": [link.to_dict() for link in self.links],
            "cylinders": [c.to_dict() for c in self.cylinders],
            "compliances": [c.to_dict() for c in self.compliances],
        }
