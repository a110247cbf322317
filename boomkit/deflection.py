"""The deflected configuration: rigid placements composed with every link's bending.

Each flexible link's beam response moves and turns the sections of its span; every
joint and frame that rides on the link is carried by the section it sits at (its
projection onto the span). Writing those section transforms into a copy of the
Pinocchio model's joint and frame placements lets Pinocchio's own forward kinematics
compose the whole chain, so that each distal link is carried by the bent proximal
ones for any tree.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from boomkit.beam import BeamStiffness, CantileverLoad, SectionResponse, response
from boomkit.model import FlexLink, Load
from boomkit.statics import LinkTable, LoadCase, StaticsResult

__all__ = ["Deflector", "LinkDeflection", "PoseState", "Shape", "section_transform"]

#: A deflected shape: section positions [m] → their response (see :mod:`boomkit.beam`).
Shape = Callable[[np.ndarray], SectionResponse]


def section_transform(link: FlexLink, sections: SectionResponse, k: int) -> pin.SE3:
    """Rigid motion, in the joint frame, of the material attached to section ``k``.

    A point p attached to the section at s maps to R (p − s·e) + s·e + u, with u and
    R = exp(r) the section's displacement and rotation.
    """
    rot = pin.exp3(link.jRb @ sections.rotation[k])
    centre = sections.x[k] * link.axis
    shift = centre + link.jRb @ sections.displacement[k] - rot @ centre
    return pin.SE3(rot, shift)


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

    def __post_init__(self) -> None:
        for name in (
            "tip_rigid",
            "tip_deflected",
            "elastic_tip_displacement",
            "elastic_tip_rotation",
        ):
            if np.shape(getattr(self, name)) != (3,):
                raise ValueError(f"LinkDeflection.{name} must have shape (3,)")

    @property
    def tip_deflection(self) -> np.ndarray:
        """Tip displacement from its rigid position, base frame, in [m], (3,)."""
        return self.tip_deflected - self.tip_rigid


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
    """

    q: np.ndarray
    joint_names: tuple[str, ...]
    frame: str
    load: Load
    endpoint_rigid: np.ndarray
    endpoint_deflected: np.ndarray
    gravity_torque: np.ndarray
    joint_wrench: np.ndarray
    links: tuple[LinkDeflection, ...]
    oMi_rigid: np.ndarray
    oMi_deflected: np.ndarray
    oMf_rigid: np.ndarray
    oMf_deflected: np.ndarray
    static_torque: np.ndarray | None = None

    def __post_init__(self) -> None:
        if self.static_torque is None:
            object.__setattr__(self, "static_torque", self.gravity_torque)
        n = len(self.joint_names)
        checks = {
            "q": (n,),
            "endpoint_rigid": (3,),
            "endpoint_deflected": (3,),
            "gravity_torque": (n,),
            "joint_wrench": (n, 6),
            "oMi_rigid": (n + 1, 4, 4),
            "oMi_deflected": (n + 1, 4, 4),
            "oMf_deflected": np.shape(self.oMf_rigid),
        }
        for name, shape in checks.items():
            if np.shape(getattr(self, name)) != shape:
                raise ValueError(
                    f"PoseState.{name} has shape {np.shape(getattr(self, name))}, expected {shape}"
                )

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


class Deflector:
    """Composes beam responses into the deflected configuration for one load case."""

    def __init__(self, case: LoadCase) -> None:
        self.case = case
        model = case.model
        self.model = model.copy()
        self.data = self.model.createData()
        self._sites: list[tuple[LinkTable, list[int], list[int], np.ndarray]] = []
        for t in case.tables:
            j = t.link.joint_id
            joints = list(t.child_joints)
            frames = [
                i for i, f in enumerate(model.frames) if f.parentJoint == j and f.type != pin.JOINT
            ]
            points = np.array([model.frames[i].placement.translation for i in frames])
            self._sites.append((t, joints, frames, points.reshape(-1, 3) @ t.link.axis))

    def deflect(
        self,
        q_pin: np.ndarray,
        statics: StaticsResult,
        shapes: Sequence[Shape | None] | None = None,
    ) -> list[tuple[np.ndarray, np.ndarray]]:
        """Deflect the chain at ``q_pin``; ``self.data`` then holds its kinematics.

        Args:
            q_pin: Pinocchio configuration, (nq,).
            statics: the statics at ``q_pin`` (for the beam loads).
            shapes: optional per-link replacements of the beam model: a callable that
                returns the section response at given positions (for instance a shape
                estimated from inclinometers); ``None`` entries use the beam model.

        Returns:
            Per flexible link, its elastic tip displacement and rotation vector in
            the joint frame.
        """
        base, dmodel = self.case.model, self.model
        liMi = self.case.data.liMi
        tips = []
        for k_link, ((t, joints, frames, frame_s), load) in enumerate(
            zip(self._sites, statics.beam_loads, strict=True)
        ):
            link = t.link
            # Sections at the current origins of the child joints (telescopic ones move),
            # the frames riding on the link, and the tip, last.
            child_s = [float(np.asarray(liMi[c].translation) @ link.axis) for c in joints]
            s = np.clip(np.concatenate([child_s, frame_s, [load.length]]), 0.0, load.length)
            shape = None if shapes is None else shapes[k_link]
            sections = response(t.stiffness, load, s) if shape is None else shape(s)
            for k, c in enumerate(joints):
                dmodel.jointPlacements[c] = (
                    section_transform(link, sections, k) * base.jointPlacements[c]
                )
            for k, i in enumerate(frames, start=len(joints)):
                dmodel.frames[i].placement = (
                    section_transform(link, sections, k) * base.frames[i].placement
                )
            tips.append((link.jRb @ sections.displacement[-1], link.jRb @ sections.rotation[-1]))
        pin.forwardKinematics(dmodel, self.data, q_pin)
        pin.updateFramePlacements(dmodel, self.data)
        return tips
