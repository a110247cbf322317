"""A load case: a set of load terms, the registry of load kinds, and their columns.

:class:`Load` keeps today's constructor (``Load(density=7000, payload=200)``) beside
terms (``Load(LineMass(29.5, links=("boom2",)), PointMass(350, Site("boom3", 1.0)))``)
and stays hashable: it keys the engine's cache. Everything that lists load kinds — the
command line, a study's columns, calibration's load-case check, plot titles — reads
:data:`TERMS` and the terms themselves.
"""

from __future__ import annotations

import argparse
import itertools
import math
from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from typing import Any

from boomkit.errors import LoadError
from boomkit.loads.base import LoadTerm
from boomkit.loads.forces import PointForce, TipForce, Wind
from boomkit.loads.masses import Density, LineMass, Payload, PointMass
from boomkit.numbers import decimal

__all__ = [
    "TERMS",
    "Load",
    "LoadColumn",
    "add_load_arguments",
    "column_kind",
    "file_load_columns",
    "load_cases_from_arguments",
    "register",
    "study_columns",
]

#: The load kinds by name, in the order their terms and columns are listed.
TERMS: dict[str, type[LoadTerm]] = {
    cls.kind: cls for cls in (Density, Payload, LineMass, Wind, TipForce, PointMass, PointForce)
}


def register(cls: type[LoadTerm]) -> type[LoadTerm]:
    """Add a load kind to :data:`TERMS` (a class decorator): its flag joins every command.

    Raises:
        LoadError: the kind's name or flag is already taken by another class.
    """
    if not (isinstance(cls, type) and issubclass(cls, LoadTerm)) or not cls.kind:
        raise LoadError(f"a load kind is a LoadTerm subclass with a kind, got {cls!r}")
    for other in TERMS.values():
        if other is not cls and (other.kind == cls.kind or (cls.flag and other.flag == cls.flag)):
            raise LoadError(f"load kind '{cls.kind}' ({cls.flag}) clashes with {other.__name__}")
    TERMS[cls.kind] = cls
    return cls


def _order(term: LoadTerm) -> int:
    kinds = list(TERMS)
    return kinds.index(term.kind) if term.kind in TERMS else len(kinds)


class Load:
    """A load case: a set of load terms, plus the keywords of the classic load case.

    Args:
        *terms: load terms (:mod:`boomkit.loads`).
        density: equivalent density of every flexible link [kg/m³] (:class:`Density`);
            ``None`` keeps the URDF masses.
        payload: point mass at the endpoint frame [kg] (:class:`Payload`).
        line_mass: mass along every flexible link [kg/m] (:class:`LineMass`).
        wind_pressure: wind on every flexible link's side area [Pa] (:class:`Wind`).
        wind_direction: the wind's direction, base frame, (3,).
        tip_force: a force at the endpoint frame, base frame [N], (3,) (:class:`TipForce`).

    Raises:
        LoadError: an invalid value, or two terms of one kind at one place.
    """

    __slots__ = ("terms",)
    terms: tuple[LoadTerm, ...]

    def __init__(
        self,
        *terms: LoadTerm,
        density: float | None = None,
        payload: float = 0.0,
        line_mass: float = 0.0,
        wind_pressure: float = 0.0,
        wind_direction: Sequence[float] = (0.0, 1.0, 0.0),
        tip_force: Sequence[float] = (0.0, 0.0, 0.0),
    ) -> None:
        given: list[LoadTerm] = [] if density is None else [Density(density)]
        given += [
            Payload(payload),
            LineMass(line_mass),
            Wind(wind_pressure, wind_direction),  # type: ignore[arg-type]
            TipForce(tip_force),  # type: ignore[arg-type]
        ]
        for term in terms:
            if not isinstance(term, LoadTerm):
                raise LoadError(f"a load case is made of load terms (boomkit.loads), got {term!r}")
        kept = sorted((t for t in [*given, *terms] if not t.is_null()), key=_order)
        seen: dict[str, LoadTerm] = {}
        for term in kept:
            for column in term.columns():
                if column in seen:
                    raise LoadError(
                        f"the load case has {seen[column].describe()} and {term.describe()} at "
                        "the same place; give each load once (add them up)"
                    )
                seen[column] = term
        object.__setattr__(self, "terms", tuple(kept))

    def __setattr__(self, name: str, value: object) -> None:
        raise AttributeError("a Load is immutable; make a new one")

    def __reduce__(self) -> tuple[Any, ...]:
        return (Load, self.terms)

    def __eq__(self, other: object) -> bool:
        return isinstance(other, Load) and self.terms == other.terms

    def __hash__(self) -> int:
        return hash(self.terms)

    def __repr__(self) -> str:
        return f"Load({', '.join(repr(t) for t in self.terms)})"

    def of(self, kind: type[LoadTerm]) -> tuple[LoadTerm, ...]:
        """The terms of one kind."""
        return tuple(t for t in self.terms if isinstance(t, kind))

    # -- the classic load case's fields, read from the terms --------------------------
    @property
    def density(self) -> float | None:
        """The density of every flexible link [kg/m³], ``None`` unless one is given unscoped."""
        return next((t.value for t in self.of(Density) if t.links is None), None)  # type: ignore[attr-defined]

    @property
    def payload(self) -> float:
        """The payload at the endpoint [kg]."""
        return float(sum(t.mass for t in self.of(Payload)))  # type: ignore[attr-defined]

    @property
    def line_mass(self) -> float:
        """The line mass on every flexible link [kg/m] (unscoped terms)."""
        return float(sum(t.per_length for t in self.of(LineMass) if t.links is None))  # type: ignore[attr-defined]

    @property
    def wind_pressure(self) -> float:
        """The wind pressure on every flexible link [Pa] (unscoped terms)."""
        return float(sum(t.pressure for t in self.of(Wind) if t.links is None))  # type: ignore[attr-defined]

    @property
    def wind_direction(self) -> tuple[float, float, float]:
        """The direction of the first wind, base frame (+y without wind)."""
        winds = self.of(Wind)
        return winds[0].direction if winds else (0.0, 1.0, 0.0)  # type: ignore[attr-defined]

    @property
    def tip_force(self) -> tuple[float, float, float]:
        """The tip force, base frame [N]."""
        tips = self.of(TipForce)
        return tips[0].force if tips else (0.0, 0.0, 0.0)  # type: ignore[attr-defined]

    @property
    def external(self) -> bool:
        """Whether the case has loads other than masses (wind, forces)."""
        return any(type(t).forces is not LoadTerm.forces for t in self.terms)

    # -- what it is -------------------------------------------------------------------
    def describe(self) -> str:
        """The load case in a few words, every term with its scope, for labels and titles."""
        every = any(isinstance(t, Density) and t.links is None for t in self.terms)
        parts = [] if every else ["URDF masses"]
        return ", ".join(parts + [t.describe() for t in self.terms])

    def columns(self) -> dict[str, float | None]:
        """Every term's study columns and values [SI]."""
        out: dict[str, float | None] = {}
        for term in self.terms:
            out.update(term.columns())
        return out

    def to_dict(self) -> dict[str, object]:
        """The load case as JSON: its description and terms (with scopes), SI units.

        The classic fields (``density`` … ``tip_force``) are kept beside the terms.
        """
        return {
            "description": self.describe(),
            "terms": [t.to_dict() for t in self.terms],
            "density": self.density,
            "payload": self.payload,
            "line_mass": self.line_mass,
            "wind_pressure": self.wind_pressure,
            "wind_direction": list(self.wind_direction),
            "tip_force": list(self.tip_force),
        }


def study_columns(loads: Sequence[Load]) -> tuple[list[str], list[list[float | None]]]:
    """The load columns of a study and each load case's values in them.

    The columns every study has (density, payload, line mass) come first, then those of
    the terms the load cases use, in kind order; a case without a term has the kind's
    :meth:`~boomkit.loads.LoadTerm.absent` value (``None``: an empty cell).

    Returns:
        The column names (units in the names) and, per load case, its values.
    """
    owner: dict[str, type[LoadTerm]] = {}
    for cls in TERMS.values():
        for name in cls.always:
            owner[name] = cls
    for term in sorted((t for ld in loads for t in ld.terms), key=_order):
        for name in term.columns():
            owner.setdefault(name, type(term))
    names = list(owner)
    rows = []
    for ld in loads:
        values = ld.columns()
        rows.append([values[n] if n in values else owner[n].absent(n) for n in names])
    return names, rows


def column_kind(column: str) -> type[LoadTerm] | None:
    """The load kind a results file's column belongs to, ``None`` for other columns."""
    return next((cls for cls in TERMS.values() if cls.owns(column)), None)


def same_value(a: float | None, b: float | None) -> bool:
    """Whether two load-column values are the same (``None``, an empty cell, only itself)."""
    if a is None or b is None:
        return a is b
    return math.isclose(a, b, rel_tol=1e-9, abs_tol=1e-12)


@dataclass(frozen=True)
class LoadColumn:
    """A load column of a results file, against a load case.

    Attributes:
        name: the column.
        kind: the load kind it belongs to.
        expected: what the load case puts there (``None``: an empty cell).
        found: the values the file's rows hold there (the kind's absent value where the
            file lacks the column).
    """

    name: str
    kind: type[LoadTerm]
    expected: float | None
    found: frozenset[float | None]

    @property
    def agrees(self) -> bool:
        """Every row holds the load case's value."""
        return all(same_value(f, self.expected) for f in self.found)


def file_load_columns(
    path: str, header: Sequence[str], rows: Sequence[Sequence[str]], load: Load, error: type
) -> list[LoadColumn]:
    """Every load column of a file (any kind's) and of ``load``, with what the rows hold.

    The one comparison of a file's load columns with a load case: a study's rows fitted
    by ``calibrate``, a trajectory drawn by ``view --path``.

    Args:
        path: the file, as messages name it.
        header: its column names.
        rows: its rows of cells.
        load: the load case to compare with.
        error: the :class:`~boomkit.errors.FileError` kind raised for a cell that is no
            number.
    """
    names, values = study_columns([load])
    expected = dict(zip(names, values[0], strict=True))
    columns = [c for c in header if column_kind(c) is not None]
    columns += [c for c in names if c not in header]
    out = []
    for column in columns:
        kind = column_kind(column)
        assert kind is not None
        found: set[float | None] = set()
        if column in header:
            k = header.index(column)
            for cell in sorted({row[k].strip() for row in rows if k < len(row)}):
                try:
                    found.add(None if cell == "" else decimal(cell))
                except ValueError:
                    raise error(path, f"column '{column}' holds {cell!r}, not a number") from None
        else:
            found.add(kind.absent(column))
        value = expected[column] if column in expected else kind.absent(column)
        out.append(LoadColumn(column, kind, value, frozenset(found)))
    return out


def add_load_arguments(parser: argparse.ArgumentParser, many: bool = False) -> None:
    """Every load kind's options; ``many``: a study's (several values: several cases)."""
    for cls in TERMS.values():
        cls.add_arguments(parser, many)


def load_cases_from_arguments(args: argparse.Namespace, many: bool = False) -> tuple[Load, ...]:
    """The load cases the options give: every combination of the kinds' alternatives."""
    alternatives: list[Iterable[tuple[LoadTerm, ...]]] = [
        cls.from_arguments(args, many) for cls in TERMS.values()
    ]
    return tuple(
        Load(*itertools.chain.from_iterable(combo)) for combo in itertools.product(*alternatives)
    )
