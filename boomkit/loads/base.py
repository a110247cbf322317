"""What every load term is: its base class, where it acts, and what it contributes.

A load case is a set of *load terms* (:class:`LoadTerm`): a density, a payload, a
line mass, a wind, a point force … Each term is one small frozen dataclass, declared
in one module of this package, that knows its fields and their units, validates
itself, says what it is (:meth:`LoadTerm.describe`, :meth:`LoadTerm.columns`,
:meth:`LoadTerm.to_dict`), reads itself from the command line, and contributes to the
statics through two hooks:

* :meth:`LoadTerm.masses` — masses, which change the inertias Pinocchio sees: a link's
  own mass replaced (:class:`OwnMass`), mass per metre along a link
  (:class:`MassPerLength`), or a point mass rigidly attached to a joint's body
  (:class:`PointMassAt`);
* :meth:`LoadTerm.forces` — external forces: per length along a link
  (:class:`ForcePerLength`) or at a point of a joint's body (:class:`PointForceAt`),
  both given in the base frame.

The statics (:mod:`boomkit.statics`) loop over these contributions and nothing else, so
a new load kind is one class (see :mod:`boomkit.loads.masses` and
:mod:`boomkit.loads.forces` for the built-in ones, and :func:`register`).
Pure Python and numpy: nothing here imports Pinocchio.
"""

from __future__ import annotations

import argparse
import math
import re
from collections.abc import Iterable, Sequence
from dataclasses import dataclass, field, fields
from typing import TYPE_CHECKING, Any, ClassVar

import numpy as np

from boomkit.errors import LoadError
from boomkit.numbers import decimal

if TYPE_CHECKING:
    from boomkit.model import FlexLink

__all__ = [
    "Context",
    "ForcePerLength",
    "LoadTerm",
    "MassPerLength",
    "OwnMass",
    "PointForceAt",
    "PointMassAt",
    "Site",
    "number",
    "parse_links",
    "parse_site",
]


# -- what a term contributes ------------------------------------------------------------
@dataclass(frozen=True)
class OwnMass:
    """A flexible link's own mass replaced, distributed as its URDF mass is.

    Attributes:
        link: index of the flexible link (engine order).
        mass: its new own mass [kg].
    """

    link: int
    mass: float


@dataclass(frozen=True)
class MassPerLength:
    """Mass added uniformly along a flexible link's span.

    Attributes:
        link: index of the flexible link (engine order).
        per_length: mass per metre [kg/m].
    """

    link: int
    per_length: float


@dataclass(frozen=True)
class PointMassAt:
    """A point mass rigidly attached to the body of a joint.

    Attributes:
        joint: Pinocchio id of the joint whose body carries it.
        point: where, in that joint's frame [m], (3,).
        mass: [kg].
    """

    joint: int
    point: np.ndarray
    mass: float


@dataclass(frozen=True)
class ForcePerLength:
    """A force per length along a flexible link, fixed in the base frame.

    The force per metre is ``scale × v`` where ``v`` is ``vector``, or, with ``normal``,
    its part normal to the span (as a pressure acts on a side area).

    Attributes:
        link: index of the flexible link (engine order).
        vector: the base-frame vector, (3,) (a pressure times a direction [Pa], say).
        scale: the factor turning it into a force per length (area per length [m], say).
        normal: only the part of ``vector`` normal to the span acts.
    """

    link: int
    vector: np.ndarray
    scale: float = 1.0
    normal: bool = False


@dataclass(frozen=True)
class PointForceAt:
    """A force at a point of a joint's body, fixed in the base frame.

    Attributes:
        joint: Pinocchio id of the joint whose body takes it.
        point: where, in that joint's frame [m], (3,).
        force: the force in the base frame [N], (3,).
    """

    joint: int
    point: np.ndarray
    force: np.ndarray


# -- where a term acts ------------------------------------------------------------------
@dataclass(frozen=True)
class Site:
    """Where a point load acts: a fraction of a flexible link's span, a frame, or the endpoint.

    Attributes:
        link: the flexible link, with ``fraction``; or ``None``.
        fraction: position along that link's (URDF) span, 0 at its joint, 1 at its tip.
        frame: a frame whose origin it is at; ``None`` with no link means the endpoint.
    """

    link: str | None = None
    fraction: float | None = None
    frame: str | None = None

    def __post_init__(self) -> None:
        if self.link is not None:
            if self.fraction is None or not (0.0 <= self.fraction <= 1.0):
                raise LoadError(
                    f"a position along link '{self.link}' is a fraction of its span from 0 to "
                    f"1, got {self.fraction!r}"
                )

    def label(self) -> str:
        """The site as written on the command line (``boom2:0.5``, ``tip``, ``endpoint``)."""
        if self.link is not None:
            return f"{self.link}:{self.fraction:g}"
        return self.frame or "endpoint"

    def to_dict(self) -> dict[str, object]:
        """The site as JSON: the link and fraction, or the frame."""
        if self.link is not None:
            return {"link": self.link, "fraction": self.fraction}
        return {"frame": self.frame}


@dataclass(frozen=True)
class Context:
    """What a term needs to know of the boom to say where it acts.

    Attributes:
        links: the flexible links, in engine order.
        frame_joint: Pinocchio id of the joint carrying the endpoint frame.
        frame_point: the endpoint frame's origin in that joint's frame [m], (3,).
        frames: every frame by name: (parent joint id, origin in its frame [m]).
    """

    links: tuple[FlexLink, ...]
    frame_joint: int
    frame_point: np.ndarray
    frames: dict[str, tuple[int, np.ndarray]] = field(repr=False)

    def link_indices(self, names: Sequence[str] | None) -> tuple[int, ...]:
        """Indices of the flexible links ``names``; every flexible link for ``None``.

        Raises:
            LoadError: a name that is no flexible link.
        """
        every = [link.name for link in self.links]
        if names is None:
            return tuple(range(len(every)))
        out = []
        for name in names:
            if name not in every:
                listed = ", ".join(every) or "none"
                raise LoadError(
                    f"'{name}' is not a flexible link of this boom (a load along a span needs a "
                    f"link with a <beam>); flexible links are: {listed}"
                )
            if every.index(name) in out:
                raise LoadError(f"link '{name}' is named twice in one load's links")
            out.append(every.index(name))
        return tuple(out)

    def point(self, site: Site | None) -> tuple[int, np.ndarray]:
        """The joint whose body a site is on and its position in that joint's frame [m].

        Raises:
            LoadError: a site on a link that does not bend.
            LoadError: a frame that does not exist.
        """
        if site is None or (site.link is None and site.frame is None):
            return self.frame_joint, self.frame_point
        if site.link is not None:
            k = self.link_indices([site.link])[0]
            link = self.links[k]
            assert site.fraction is not None
            return link.joint_id, site.fraction * link.length * link.axis
        assert site.frame is not None
        if site.frame not in self.frames:
            raise LoadError(
                f"no frame '{site.frame}' to put the load at; give LINK:FRACTION (a flexible "
                "link) or one of the URDF's links or frames"
            )
        joint, point = self.frames[site.frame]
        return joint, point


# -- the base class ---------------------------------------------------------------------
class LoadTerm:
    """One term of a load case (a frozen dataclass in each subclass).

    Class attributes a subclass sets:
        kind: the term's name in JSON, in columns and in the registry (``line_mass``).
        flag: its command-line option (``--line-mass``); ``""`` for none.
        metavar, help: for that option's help.
        cases: in a study, several values of the flag are several load cases
            (``--density 7000 19646``); otherwise the flag repeats and every value is a
            term of the same case.
        always: columns that lead every study, used or not (the density, payload and
            line mass columns), so that a study's rows keep their shape whatever its
            options; other columns appear only in studies whose load cases use them.
        prefixes: how this kind's column names begin (a results file's load columns
            are told from its other columns by them).
    """

    kind: ClassVar[str] = ""
    flag: ClassVar[str] = ""
    metavar: ClassVar[str | tuple[str, ...]] = "VALUE"
    help: ClassVar[str] = ""
    cases: ClassVar[bool] = False
    always: ClassVar[tuple[str, ...]] = ()
    prefixes: ClassVar[tuple[str, ...]] = ()

    # -- contributions (override what applies) ----------------------------------------
    def masses(self, ctx: Context) -> Iterable[OwnMass | MassPerLength | PointMassAt]:
        """The masses this term adds or replaces (they change the inertias)."""
        return ()

    def forces(self, ctx: Context) -> Iterable[ForcePerLength | PointForceAt]:
        """The external forces this term applies."""
        return ()

    # -- what it is -------------------------------------------------------------------
    def is_null(self) -> bool:
        """Whether the term loads nothing (a zero payload): left out of its load case."""
        return False

    def describe(self) -> str:
        """The term in a few words with its unit, for labels and titles."""
        raise NotImplementedError

    def columns(self) -> dict[str, float | None]:
        """The term's columns in a study (names with units) and their values [SI]."""
        raise NotImplementedError

    @classmethod
    def owns(cls, column: str) -> bool:
        """Whether a results file's column is one of this kind's."""
        return bool(cls.prefixes) and column.startswith(cls.prefixes)

    @classmethod
    def absent(cls, column: str) -> float | None:
        """The value of one of this kind's columns in a load case without the term."""
        return 0.0

    def to_dict(self) -> dict[str, object]:
        """The term as JSON: its kind and fields (SI units), scopes included."""
        out: dict[str, object] = {"kind": self.kind}
        for f in fields(self):  # type: ignore[arg-type]
            value = getattr(self, f.name)
            if isinstance(value, Site):
                value = value.to_dict()
            elif isinstance(value, tuple):
                value = list(value)
            out[f.name] = value
        return out

    # -- the command line -------------------------------------------------------------
    @classmethod
    def add_arguments(cls, parser: argparse.ArgumentParser, many: bool) -> None:
        """Add the term's option(s); ``many``: a study's, taking several load cases."""
        if not cls.flag:
            return
        nargs = len(cls.metavar) if isinstance(cls.metavar, tuple) else None
        # Not given is no term: no "(default: None)" in the help either.
        if many and cls.cases:
            parser.add_argument(
                cls.flag,
                nargs="+",
                metavar=cls.metavar,
                default=argparse.SUPPRESS,
                help=cls.help + " (several: one load case each)",
            )
        else:
            parser.add_argument(
                cls.flag,
                action="append",
                nargs=nargs,
                metavar=cls.metavar,
                default=argparse.SUPPRESS,
                help=cls.help + " (repeatable)",
            )

    @classmethod
    def from_arguments(cls, args: argparse.Namespace, many: bool) -> list[tuple[LoadTerm, ...]]:
        """The alternatives this kind's options give: one tuple of terms per load case.

        A single-case command gets one alternative (every repeated value in it); a
        study gets one per value of a ``cases`` option. ``[()]`` when not given.
        """
        if not cls.flag:
            return [()]
        values = getattr(args, cls.flag.lstrip("-").replace("-", "_"), None)
        if not values:
            return [()]
        terms = [cls.parse(" ".join(v) if isinstance(v, list) else str(v)) for v in values]
        if many and cls.cases:
            return [(t,) for t in terms]
        return [tuple(terms)]

    @classmethod
    def parse(cls, text: str) -> LoadTerm:
        """The term a command-line value writes (``29.5@boom1,boom2``)."""
        raise NotImplementedError


# -- helpers for terms ------------------------------------------------------------------
def number(
    name: str, value: object, unit: str, high: float, what: str = "", positive: bool = False
) -> float:
    """``value`` as a finite float ≥ 0 (> 0 if ``positive``) and ≤ ``high``, or a LoadError.

    ``what`` says what the value must be (``a mass ≥ 0 in kg``; ``≥ 0 in UNIT`` by
    default). ``high`` is orders of magnitude beyond any boom (an implausible load is the
    deflection check's to refuse), so that no number overflows.
    """
    if isinstance(value, bool) or not isinstance(value, int | float | np.floating | np.integer):
        raise LoadError(f"{name} must be a number, got {value!r}")
    v = float(value)
    if not math.isfinite(v) or v < 0 or (positive and v == 0):
        raise LoadError(f"{name} must be {what or f'≥ 0 in {unit}'}, got {value!r}")
    if v > high:
        raise LoadError(
            f"{name} {v:g} {unit} is beyond any boom's load (at most {high:g} {unit} is taken); "
            "check the unit"
        )
    return v


def vector(name: str, value: object, unit: str, high: float) -> tuple[float, float, float]:
    """``value`` as a finite 3-vector of norm at most ``high``, or a :class:`LoadError`."""
    try:
        out = tuple(float(v) for v in value)  # type: ignore[attr-defined]
    except (TypeError, ValueError):
        raise LoadError(f"{name} must be a 3-vector of numbers, got {value!r}") from None
    if len(out) != 3 or not all(math.isfinite(v) for v in out):
        raise LoadError(f"{name} must be a finite 3-vector in {unit}, got {value!r}")
    if math.sqrt(sum(v * v for v in out)) > high:
        raise LoadError(
            f"{name} {out} {unit} is beyond any boom's load (at most {high:g} {unit} is taken); "
            "check the unit"
        )
    return out[0], out[1], out[2]


def links_tuple(name: str, links: object) -> tuple[str, ...] | None:
    """A scope as a tuple of link names (``None``: every flexible link)."""
    if links is None:
        return None
    if isinstance(links, str):
        links = (links,)
    try:
        out: tuple[object, ...] = tuple(links)  # type: ignore[arg-type]
    except TypeError:
        raise LoadError(f"{name}: links must be link names, got {links!r}") from None
    if not out or not all(isinstance(n, str) and n for n in out):
        raise LoadError(f"{name}: links must be link names, got {links!r}")
    return tuple(str(n) for n in out)


_NAME = r"[^\s,@:]+"


def parse_links(flag: str, text: str) -> tuple[str, tuple[str, ...] | None]:
    """Split ``VALUE[@LINK,LINK…]`` into the value text and the link names."""
    value, sep, scope = text.partition("@")
    if not sep:
        return value, None
    names = scope.split(",")
    if not all(re.fullmatch(_NAME, n) for n in names):
        raise LoadError(
            f"{flag} {text}: after '@' come link names separated by commas (e.g. 29.5@boom1,boom2)"
        )
    return value, tuple(names)


def parse_site(flag: str, text: str) -> tuple[str, Site]:
    """Split ``VALUE@LINK:FRACTION`` or ``VALUE@FRAME`` into the value text and the site."""
    value, sep, where = text.partition("@")
    if not sep or not where:
        raise LoadError(
            f"{flag} {text}: say where it acts, @LINK:FRACTION (a flexible link, 0 at its "
            "joint, 1 at its tip) or @FRAME, e.g. 350@boom2:0.5"
        )
    link, colon, fraction = where.partition(":")
    if not re.fullmatch(_NAME, link):
        raise LoadError(f"{flag} {text}: '{link}' is not a link or frame name")
    if not colon:
        return value, Site(frame=link)
    try:
        f = decimal(fraction)
    except ValueError:
        raise LoadError(
            f"{flag} {text}: the position along '{link}' must be a fraction of its span "
            f"from 0 to 1, got '{fraction}'"
        ) from None
    return value, Site(link=link, fraction=f)


def argument_number(text: str) -> float:
    """An argparse type: a number in decimal notation (:func:`boomkit.numbers.decimal`)."""
    try:
        return decimal(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"invalid number: '{text}'") from None


def parse_scoped(cls: Any, text: str) -> Any:
    """The term of a one-number kind with links, from ``VALUE[@LINK,LINK…]``."""
    value, links = parse_links(cls.flag, text)
    return cls(parse_number(cls.flag, value), links)


def parse_number(flag: str, text: str) -> float:
    """A number written on the command line for ``flag``, or a :class:`LoadError`."""
    try:
        return decimal(text)
    except ValueError:
        raise LoadError(f"{flag}: '{text}' is not a number") from None


def scope_label(links: tuple[str, ...] | None) -> str:
    """``@boom1+boom2`` for a scoped term's column names, ``""`` for an unscoped one."""
    return "" if links is None else "@" + "+".join(links)


def scope_words(links: tuple[str, ...] | None) -> str:
    """`` on boom1, boom2`` for a scoped term's description, ``""`` for an unscoped one."""
    return "" if links is None else " on " + ", ".join(links)


def kwargs_of(term: Any) -> dict[str, Any]:
    """A term's fields as keyword arguments (to rebuild it)."""
    return {f.name: getattr(term, f.name) for f in fields(term)}
