"""What a boom is made of: its joints, links, masses and beam properties.

:func:`describe` gathers them as :class:`BoomInfo`, whose :meth:`BoomInfo.to_dict` is
the JSON form of ``boomkit info --json`` (SI units, radians).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

from boomkit.boom import Boom

__all__ = ["BeamInfo", "BoomInfo", "JointInfo", "LinkInfo", "describe"]


@dataclass(frozen=True)
class JointInfo:
    """One moving joint.

    Attributes:
        name: joint name.
        type: URDF joint type (``revolute``, ``continuous``, ``prismatic``).
        lower: lower limit [rad] or [m] (``-inf`` when unlimited).
        upper: upper limit [rad] or [m] (``inf`` when unlimited).
        axis: joint axis in its own frame, (3,).
    """

    name: str
    type: str
    lower: float
    upper: float
    axis: tuple[float, float, float]

    def to_dict(self) -> dict[str, Any]:
        """The JSON form."""
        return {
            "name": self.name,
            "type": self.type,
            "lower": self.lower,
            "upper": self.upper,
            "axis": list(self.axis),
        }


@dataclass(frozen=True)
class BeamInfo:
    """Beam properties of one flexible link.

    Attributes:
        EI: luffing bending stiffness [N·m²].
        EI_lateral: sideways bending stiffness [N·m²].
        EA: axial stiffness [N]; ``None`` when rigid in extension.
        GJ: torsional stiffness [N·m²]; ``None`` when rigid in torsion.
        A: cross-section area [m²], or ``None`` when not given.
        source: where the properties came from (URDF, side file …).
    """

    EI: float
    EI_lateral: float
    EA: float | None
    GJ: float | None
    A: float | None
    source: str

    def to_dict(self) -> dict[str, Any]:
        """The JSON form."""
        return {
            "EI": self.EI,
            "EI_lateral": self.EI_lateral,
            "EA": self.EA,
            "GJ": self.GJ,
            "A": self.A,
            "source": self.source,
        }


@dataclass(frozen=True)
class LinkInfo:
    """One link, rigid or flexible.

    Attributes:
        name: link name.
        mass: its mass [kg].
        joint: the joint it hangs on (flexible links only).
        length: its span [m] (flexible links only).
        tip: the link at its tip (flexible links only).
        beam: its beam properties; ``None`` for a rigid link.
    """

    name: str
    mass: float
    joint: str | None = None
    length: float | None = None
    tip: str | None = None
    beam: BeamInfo | None = None

    def to_dict(self) -> dict[str, Any]:
        """The JSON form: name and mass, and for a flexible link its span and beam."""
        row: dict[str, Any] = {"name": self.name, "mass": self.mass}
        if self.beam is not None:
            row.update(
                {
                    "joint": self.joint,
                    "length": self.length,
                    "tip": self.tip,
                    "beam": self.beam.to_dict(),
                }
            )
        return row


@dataclass(frozen=True)
class BoomInfo:
    """A boom's make-up, as ``boomkit info`` shows it.

    Attributes:
        urdf: path of its URDF file.
        name: the robot's name in the URDF.
        joints: its moving joints, base to tip.
        links: all its links, in the URDF model's order.
        total_mass: mass of the whole boom [kg].
        default_frame: the endpoint frame used when none is given.
    """

    urdf: str
    name: str
    joints: tuple[JointInfo, ...]
    links: tuple[LinkInfo, ...]
    total_mass: float
    default_frame: str

    @property
    def flexible(self) -> tuple[LinkInfo, ...]:
        """The flexible links."""
        return tuple(link for link in self.links if link.beam is not None)

    def to_dict(self) -> dict[str, Any]:
        """The JSON form (SI units, radians)."""
        return {
            "urdf": self.urdf,
            "joints": [j.to_dict() for j in self.joints],
            "links": [link.to_dict() for link in self.links],
            "total_mass": self.total_mass,
            "default_frame": self.default_frame,
        }


def describe(boom: Boom) -> BoomInfo:
    """The joints, links, masses and beam properties of ``boom``."""
    bm = boom.boom_model
    flex = {f.name: f for f in boom.flex_links}
    joints = tuple(
        JointInfo(
            name=n,
            type=kind,
            lower=float(lo),
            upper=float(hi),
            axis=(float(ax[0]), float(ax[1]), float(ax[2])),
        )
        for n, kind, lo, hi, ax in zip(
            boom.joint_names, bm.joint_types, boom.lower, boom.upper, bm.joint_axes, strict=True
        )
    )
    links = []
    for name in bm.link_names:
        if name not in flex:
            links.append(LinkInfo(name=name, mass=boom.link_mass(name)))
            continue
        f = flex[name]
        spec = f.spec
        beam = BeamInfo(
            EI=spec.EI,
            EI_lateral=spec.EI_lateral,
            # An infinite stiffness is a link rigid that way: no number in JSON.
            EA=None if math.isinf(spec.EA) else spec.EA,
            GJ=None if math.isinf(spec.GJ) else spec.GJ,
            A=spec.A,
            source=spec.source,
        )
        links.append(
            LinkInfo(
                name=name,
                mass=boom.link_mass(name),
                joint=f.joint_name,
                length=f.length,
                tip=f.tip_name,
                beam=beam,
            )
        )
    return BoomInfo(
        urdf=str(bm.path),
        name=bm.name,
        joints=joints,
        links=tuple(links),
        total_mass=boom.total_mass,
        default_frame=boom.default_frame,
    )
