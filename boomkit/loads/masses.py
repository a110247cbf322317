"""Load terms that are masses: a density, a payload, a line mass, a point mass.

Masses change the inertias Pinocchio sees (so the gravity torques carry them) and the
weight each flexible link bends under.
"""

from __future__ import annotations

import argparse
from collections.abc import Iterator
from dataclasses import dataclass
from typing import ClassVar

from boomkit.errors import LoadError
from boomkit.loads.base import (
    Context,
    LoadTerm,
    MassPerLength,
    OwnMass,
    PointMassAt,
    Site,
    links_tuple,
    number,
    parse_number,
    parse_scoped,
    parse_site,
    scope_label,
    scope_words,
)

__all__ = ["MIN_DENSITY", "Density", "LineMass", "Payload", "PointMass"]

#: Equivalent densities below this are a unit slip (7.85 for steel: g/cm³ meant) [kg/m³].
MIN_DENSITY = 100.0


@dataclass(frozen=True)
class Density(LoadTerm):
    """An equivalent density replacing the URDF mass of flexible links by ρ × A × L.

    The new mass is distributed as the URDF's (scaled), or uniformly when the link has
    none.

    Attributes:
        value: the density [kg/m³].
        links: the flexible links it applies to; ``None`` for every one.
    """

    value: float
    links: tuple[str, ...] | None = None

    kind: ClassVar[str] = "density"
    flag: ClassVar[str] = "--density"
    metavar: ClassVar[str] = "KG_M3[@LINKS]"
    help: ClassVar[str] = (
        "equivalent density of the flexible links [kg/m³] (mass = density × A × L); "
        "@LINK,LINK for some links only"
    )
    cases: ClassVar[bool] = True
    always: ClassVar[tuple[str, ...]] = ("density_kg_m3",)
    prefixes: ClassVar[tuple[str, ...]] = ("density_", "density@")

    def __post_init__(self) -> None:
        value = number(
            "density", self.value, "kg/m³", 1e7, "a positive number in kg/m³", positive=True
        )
        if value < MIN_DENSITY:
            raise LoadError(
                f"density {value:g} kg/m³ is lighter than any boom material (steel 7850): "
                "g/cm³ or t/m³ where kg/m³ is meant?"
            )
        object.__setattr__(self, "value", value)
        object.__setattr__(self, "links", links_tuple("density", self.links))

    def masses(self, ctx: Context) -> Iterator[OwnMass]:
        """Each link's own mass becomes density × A × L."""
        for k in ctx.link_indices(self.links):
            link = ctx.links[k]
            if link.spec.A is None:
                raise LoadError(
                    f"density load case needs the section area of link '{link.name}': "
                    'add A="..." (m²) to its <beam>'
                )
            yield OwnMass(k, self.value * link.spec.A * link.length)

    def describe(self) -> str:
        """``density 7000 kg/m³`` (``on boom1`` when scoped)."""
        return f"density {self.value:g} kg/m³{scope_words(self.links)}"

    def columns(self) -> dict[str, float | None]:
        """``density_kg_m3`` (``density@boom1_kg_m3`` when scoped)."""
        return {f"density{scope_label(self.links)}_kg_m3": self.value}

    @classmethod
    def absent(cls, column: str) -> float | None:
        """No density: the URDF masses (an empty cell)."""
        return None

    @classmethod
    def parse(cls, text: str) -> Density:
        """``7000`` or ``7000@boom1,boom2``."""
        return parse_scoped(cls, text)


@dataclass(frozen=True)
class Payload(LoadTerm):
    """A point mass hung at the endpoint frame.

    Attributes:
        mass: [kg].
    """

    mass: float

    kind: ClassVar[str] = "payload"
    flag: ClassVar[str] = "--payload"
    metavar: ClassVar[str] = "KG"
    help: ClassVar[str] = "point mass at the endpoint [kg]"
    cases: ClassVar[bool] = True
    always: ClassVar[tuple[str, ...]] = ("payload_kg",)
    prefixes: ClassVar[tuple[str, ...]] = ("payload_kg",)

    def __post_init__(self) -> None:
        object.__setattr__(
            self, "mass", number("payload", self.mass, "kg", 1e8, "a mass ≥ 0 in kg")
        )

    def is_null(self) -> bool:
        """A zero payload loads nothing."""
        return self.mass == 0

    def masses(self, ctx: Context) -> Iterator[PointMassAt]:
        """The mass at the endpoint frame's origin."""
        joint, point = ctx.point(None)
        yield PointMassAt(joint, point, self.mass)

    def describe(self) -> str:
        """``payload 200 kg``."""
        return f"payload {self.mass:g} kg"

    def columns(self) -> dict[str, float | None]:
        """``payload_kg``."""
        return {"payload_kg": self.mass}

    @classmethod
    def add_arguments(cls, parser: argparse.ArgumentParser, many: bool) -> None:
        """``--payload KG`` (a study's takes several, one load case each)."""
        if many:
            parser.add_argument(
                cls.flag,
                nargs="+",
                metavar=cls.metavar,
                default=argparse.SUPPRESS,
                help="payloads [kg] (several: one load case each)",
            )
        else:
            parser.add_argument(
                cls.flag, metavar=cls.metavar, default=argparse.SUPPRESS, help=cls.help
            )

    @classmethod
    def from_arguments(cls, args: argparse.Namespace, many: bool) -> list[tuple[LoadTerm, ...]]:
        """One payload, or a study's several (one load case each)."""
        values = getattr(args, "payload", None)
        if values is None:
            return [()]
        if not isinstance(values, list):
            values = [values]
        return [(cls.parse(str(v)),) for v in values]

    @classmethod
    def parse(cls, text: str) -> Payload:
        """``200``."""
        return cls(parse_number(cls.flag, text))


@dataclass(frozen=True)
class LineMass(LoadTerm):
    """Mass added uniformly along flexible links (the concrete in the pipeline).

    Attributes:
        per_length: [kg/m].
        links: the flexible links that carry it; ``None`` for every one.
    """

    per_length: float
    links: tuple[str, ...] | None = None

    kind: ClassVar[str] = "line_mass"
    flag: ClassVar[str] = "--line-mass"
    metavar: ClassVar[str] = "KG_PER_M[@LINKS]"
    help: ClassVar[str] = (
        "mass added along the flexible links [kg/m], e.g. concrete in the pipeline; "
        "@LINK,LINK for some links only"
    )
    always: ClassVar[tuple[str, ...]] = ("line_mass_kg_m",)
    prefixes: ClassVar[tuple[str, ...]] = ("line_mass_", "line_mass@")

    def __post_init__(self) -> None:
        object.__setattr__(self, "per_length", number("line mass", self.per_length, "kg/m", 1e6))
        object.__setattr__(self, "links", links_tuple("line mass", self.links))

    def is_null(self) -> bool:
        """No mass per metre loads nothing."""
        return self.per_length == 0

    def masses(self, ctx: Context) -> Iterator[MassPerLength]:
        """The mass per metre on each link in scope."""
        for k in ctx.link_indices(self.links):
            yield MassPerLength(k, self.per_length)

    def describe(self) -> str:
        """``line mass 29.5 kg/m`` (``on boom2`` when scoped)."""
        return f"line mass {self.per_length:g} kg/m{scope_words(self.links)}"

    def columns(self) -> dict[str, float | None]:
        """``line_mass_kg_m`` (``line_mass@boom2_kg_m`` when scoped)."""
        return {f"line_mass{scope_label(self.links)}_kg_m": self.per_length}

    @classmethod
    def parse(cls, text: str) -> LineMass:
        """``29.5`` or ``29.5@boom1,boom2``."""
        return parse_scoped(cls, text)


@dataclass(frozen=True)
class PointMass(LoadTerm):
    """A mass at a point of the boom: a clamp, a valve block, a bucket.

    Attributes:
        mass: [kg].
        at: where: a fraction of a flexible link's span, or a frame's origin.
    """

    mass: float
    at: Site

    kind: ClassVar[str] = "point_mass"
    flag: ClassVar[str] = "--point-mass"
    metavar: ClassVar[str] = "KG@LINK:FRACTION"
    prefixes: ClassVar[tuple[str, ...]] = ("point_mass@",)
    help: ClassVar[str] = (
        "a point mass [kg] at a fraction of a flexible link's span (0 at its joint, 1 at its "
        "tip), e.g. 350@boom2:0.5, or at a frame, 350@FRAME"
    )

    def __post_init__(self) -> None:
        object.__setattr__(self, "mass", number("point mass", self.mass, "kg", 1e8))
        if not isinstance(self.at, Site):
            raise LoadError(f"point mass: 'at' must be a Site, got {self.at!r}")

    def is_null(self) -> bool:
        """A zero mass loads nothing."""
        return self.mass == 0

    def masses(self, ctx: Context) -> Iterator[PointMassAt]:
        """The mass at its site."""
        joint, point = ctx.point(self.at)
        yield PointMassAt(joint, point, self.mass)

    def describe(self) -> str:
        """``point mass 350 kg at boom2:0.5``."""
        return f"point mass {self.mass:g} kg at {self.at.label()}"

    def columns(self) -> dict[str, float | None]:
        """``point_mass@boom2:0.5_kg``."""
        return {f"point_mass@{self.at.label()}_kg": self.mass}

    @classmethod
    def parse(cls, text: str) -> PointMass:
        """``350@boom2:0.5`` or ``350@FRAME``."""
        value, site = parse_site(cls.flag, text)
        return cls(parse_number(cls.flag, value), site)
