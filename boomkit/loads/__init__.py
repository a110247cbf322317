"""Load terms: every load kind one class, a load case a set of them.

A load kind is one :class:`LoadTerm` subclass in one module (``masses.py``,
``forces.py``; your own anywhere, added with :func:`register`); :class:`Load` is a load
case made of terms. The statics read only the terms' two hooks (masses, forces), and
the command line, a study's columns and the labels read only :data:`TERMS`.
"""

from boomkit.loads.base import (
    Context,
    ForcePerLength,
    LoadTerm,
    MassPerLength,
    OwnMass,
    PointForceAt,
    PointMassAt,
    Site,
)
from boomkit.loads.case import (
    TERMS,
    Load,
    LoadColumn,
    add_load_arguments,
    column_kind,
    file_load_columns,
    load_cases_from_arguments,
    register,
    study_columns,
)
from boomkit.loads.forces import PointForce, TipForce, Wind
from boomkit.loads.masses import MIN_DENSITY, Density, LineMass, Payload, PointMass

__all__ = [
    "MIN_DENSITY",
    "TERMS",
    "Context",
    "Density",
    "ForcePerLength",
    "LineMass",
    "Load",
    "LoadColumn",
    "LoadTerm",
    "MassPerLength",
    "OwnMass",
    "Payload",
    "PointForce",
    "PointForceAt",
    "PointMass",
    "PointMassAt",
    "Site",
    "TipForce",
    "Wind",
    "add_load_arguments",
    "column_kind",
    "file_load_columns",
    "load_cases_from_arguments",
    "register",
    "study_columns",
]
