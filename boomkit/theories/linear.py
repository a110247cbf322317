"""The linear theory (first order, the paper's).

The loads are computed on the rigid geometry and the cantilever responses superpose:
the engine's first response is the answer, which is the :class:`~boomkit.theories.base.Theory`
base's behaviour.
"""

from __future__ import annotations

from boomkit.theories.base import Theory, register_theory

__all__ = ["Linear"]


@register_theory
class Linear(Theory):
    """Loads on the rigid geometry; no extra sections, couples, shortening or iteration."""

    name = "linear"
