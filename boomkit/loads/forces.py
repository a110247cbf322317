"""Load terms that are forces: wind on the links, a tip force, a point force.

Forces are fixed in the base frame (wind blows one way whatever the boom's pose) and
enter the statics as external wrenches: RNEA carries them to the joints, and each
flexible link bends under those it takes.
"""

from __future__ import annotations

import argparse
import math
from collections.abc import Iterator
from dataclasses import dataclass
from typing import ClassVar

import numpy as np

from boomkit.errors import LoadError
from boomkit.loads.base import (
    Context,
    ForcePerLength,
    LoadTerm,
    PointForceAt,
    Site,
    argument_number,
    links_tuple,
    number,
    parse_links,
    parse_number,
    parse_site,
    scope_label,
    scope_words,
    vector,
)

__all__ = ["PointForce", "TipForce", "Wind"]

#: The largest force taken [N]: orders of magnitude beyond any boom.
MAX_FORCE = 1e10


def _triple(flag: str, text: str) -> tuple[float, float, float]:
    parts = text.split()
    if len(parts) != 3:
        raise LoadError(f"{flag}: give three numbers FX FY FZ, got '{text}'")
    x, y, z = (parse_number(flag, p) for p in parts)
    return x, y, z


@dataclass(frozen=True)
class Wind(LoadTerm):
    """A wind's dynamic pressure on the side area of flexible links.

    The part of the pressure normal to each span acts on the link's side area (its
    ``side_area``, or span × its visual section height), spread along the span.

    Attributes:
        pressure: dynamic pressure [Pa] (250 Pa ≈ 20 m/s).
        direction: the wind's direction in the base frame (normalised), (3,).
        links: the flexible links it blows on; ``None`` for every one.
    """

    pressure: float
    direction: tuple[float, float, float] = (0.0, 1.0, 0.0)
    links: tuple[str, ...] | None = None

    kind: ClassVar[str] = "wind"
    flag: ClassVar[str] = "--wind-pressure"
    metavar: ClassVar[str] = "PA[@LINKS]"
    prefixes: ClassVar[tuple[str, ...]] = ("wind_pressure", "wind_direction")
    help: ClassVar[str] = (
        "wind pressure on the flexible links' side area [Pa] (250 Pa ≈ 20 m/s); "
        "@LINK,LINK for some links only"
    )

    def __post_init__(self) -> None:
        object.__setattr__(self, "pressure", number("wind pressure", self.pressure, "Pa", 1e7))
        try:
            d = tuple(float(v) for v in self.direction)
        except (TypeError, ValueError):
            raise LoadError(
                f"wind direction must be a 3-vector of numbers, got {self.direction!r}"
            ) from None
        norm = math.sqrt(sum(v * v for v in d)) if len(d) == 3 else 0.0
        if not (math.isfinite(norm) and norm > 0):
            raise LoadError(f"wind direction must be a non-zero 3-vector, got {self.direction!r}")
        object.__setattr__(self, "direction", tuple(v / norm for v in d))
        object.__setattr__(self, "links", links_tuple("wind", self.links))

    def is_null(self) -> bool:
        """No pressure loads nothing."""
        return self.pressure == 0

    def forces(self, ctx: Context) -> Iterator[ForcePerLength]:
        """The pressure on each link's side area, normal to its span."""
        scope = ctx.link_indices(self.links)
        bare = [ctx.links[k].name for k in scope if ctx.links[k].side_area is None]
        if bare:
            raise LoadError(
                f"wind needs the side area of link(s) {', '.join(bare)}: give a <visual> box "
                'or add side_area="..." (m²) to the <beam>'
            )
        wind = self.pressure * np.asarray(self.direction)  # [Pa] along the direction
        for k in scope:
            link = ctx.links[k]
            yield ForcePerLength(k, wind, (link.side_area or 0.0) / link.length, normal=True)

    def describe(self) -> str:
        """``wind 250 Pa`` (with its direction when not +y, ``on boom1`` when scoped)."""
        way = "" if self.direction == (0.0, 1.0, 0.0) else " towards " + _vec(self.direction)
        return f"wind {self.pressure:g} Pa{way}{scope_words(self.links)}"

    def columns(self) -> dict[str, float | None]:
        """``wind_pressure_Pa`` and the direction ``wind_direction_x`` … (scoped: ``@LINKS``)."""
        s = scope_label(self.links)
        out: dict[str, float | None] = {f"wind_pressure{s}_Pa": self.pressure}
        for axis, v in zip("xyz", self.direction, strict=True):
            out[f"wind_direction{s}_{axis}"] = v
        return out

    @classmethod
    def add_arguments(cls, parser: argparse.ArgumentParser, many: bool) -> None:
        """``--wind-pressure PA[@LINKS]`` (repeatable) and ``--wind-direction X Y Z``."""
        super().add_arguments(parser, many)
        parser.add_argument(
            "--wind-direction",
            type=argument_number,
            nargs=3,
            metavar=("X", "Y", "Z"),
            help="wind direction in the base frame (default: 0 1 0)",
            default=argparse.SUPPRESS,
        )

    @classmethod
    def from_arguments(cls, args: argparse.Namespace, many: bool) -> list[tuple[LoadTerm, ...]]:
        """Every ``--wind-pressure`` in one load case, all along ``--wind-direction``."""
        values = getattr(args, "wind_pressure", None) or []
        direction = tuple(getattr(args, "wind_direction", (0.0, 1.0, 0.0)))
        terms = []
        for text in values:
            value, links = parse_links(cls.flag, str(text))
            terms.append(cls(parse_number(cls.flag, value), direction, links))  # type: ignore[arg-type]
        return [tuple(terms)]

    @classmethod
    def parse(cls, text: str) -> Wind:
        """``250`` or ``250@boom1,boom2`` (blowing along +y)."""
        value, links = parse_links(cls.flag, text)
        return cls(parse_number(cls.flag, value), links=links)


def _vec(v: tuple[float, ...]) -> str:
    return "(" + ", ".join(f"{x:g}" for x in v) + ")"


@dataclass(frozen=True)
class TipForce(LoadTerm):
    """A force at the endpoint frame, fixed in the base frame.

    Attributes:
        force: [N], base frame, (3,).
    """

    force: tuple[float, float, float]

    kind: ClassVar[str] = "tip_force"
    flag: ClassVar[str] = "--tip-force"
    metavar: ClassVar[tuple[str, ...]] = ("FX", "FY", "FZ")
    prefixes: ClassVar[tuple[str, ...]] = ("tip_force_",)
    help: ClassVar[str] = "force at the endpoint, base frame [N]"

    def __post_init__(self) -> None:
        object.__setattr__(self, "force", vector("tip force", self.force, "N", MAX_FORCE))

    def is_null(self) -> bool:
        """No force loads nothing."""
        return not any(self.force)

    def forces(self, ctx: Context) -> Iterator[PointForceAt]:
        """The force at the endpoint frame's origin."""
        joint, point = ctx.point(None)
        yield PointForceAt(joint, point, np.asarray(self.force, dtype=float))

    def describe(self) -> str:
        """``tip force (0, 0, -2000) N``."""
        return f"tip force {_vec(self.force)} N"

    def columns(self) -> dict[str, float | None]:
        """``tip_force_x_N``, ``tip_force_y_N``, ``tip_force_z_N``."""
        return {f"tip_force_{a}_N": v for a, v in zip("xyz", self.force, strict=True)}

    @classmethod
    def parse(cls, text: str) -> TipForce:
        """``FX FY FZ``."""
        return cls(_triple(cls.flag, text))


@dataclass(frozen=True)
class PointForce(LoadTerm):
    """A force at a point of the boom, fixed in the base frame (a hose pulling, a gust on a box).

    Attributes:
        force: [N], base frame, (3,).
        at: where: a fraction of a flexible link's span, or a frame's origin.
    """

    force: tuple[float, float, float]
    at: Site

    kind: ClassVar[str] = "point_force"
    flag: ClassVar[str] = "--point-force"
    metavar: ClassVar[tuple[str, ...]] = ("FX", "FY", "FZ@LINK:FRACTION")
    prefixes: ClassVar[tuple[str, ...]] = ("point_force@",)
    help: ClassVar[str] = (
        "a force [N], base frame, at a fraction of a flexible link's span or at a frame, "
        "e.g. 0 500 0@boom2:0.5"
    )

    def __post_init__(self) -> None:
        object.__setattr__(self, "force", vector("point force", self.force, "N", MAX_FORCE))
        if not isinstance(self.at, Site):
            raise LoadError(f"point force: 'at' must be a Site, got {self.at!r}")

    def is_null(self) -> bool:
        """No force loads nothing."""
        return not any(self.force)

    def forces(self, ctx: Context) -> Iterator[PointForceAt]:
        """The force at its site."""
        joint, point = ctx.point(self.at)
        yield PointForceAt(joint, point, np.asarray(self.force, dtype=float))

    def describe(self) -> str:
        """``point force (0, 500, 0) N at boom2:0.5``."""
        return f"point force {_vec(self.force)} N at {self.at.label()}"

    def columns(self) -> dict[str, float | None]:
        """``point_force@boom2:0.5_x_N`` … ."""
        label = self.at.label()
        return {f"point_force@{label}_{a}_N": v for a, v in zip("xyz", self.force, strict=True)}

    @classmethod
    def parse(cls, text: str) -> PointForce:
        """``FX FY FZ@boom2:0.5`` or ``FX FY FZ@FRAME``."""
        value, site = parse_site(cls.flag, text)
        return cls(_triple(cls.flag, value), site)
