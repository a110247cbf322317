"""The theories of the engine, registered by name (see :mod:`boomkit.theories.base`).

A new theory is a module here with a registered :class:`Theory` subclass, imported
below.
"""

from __future__ import annotations

from boomkit.theories.base import (
    THEORIES,
    Chain,
    Evaluation,
    Response,
    Theory,
    register_theory,
    theory_named,
)
from boomkit.theories.linear import Linear
from boomkit.theories.second_order import SecondOrder

__all__ = [
    "DEFAULT_THEORY",
    "THEORIES",
    "Chain",
    "Evaluation",
    "Linear",
    "Response",
    "SecondOrder",
    "Theory",
    "register_theory",
    "theory_named",
]

#: The theory used when none is named (the README says why).
DEFAULT_THEORY = Linear.name
