"""Defaults that signatures and command-line options share, in a module that imports nothing.

They belong to :mod:`boomkit.worst` and :mod:`boomkit.sensors`, which export them
under the same names; they live here so that :mod:`boomkit.boom` and the ``boomkit``
command can name them without loading those modules (``boomkit pose`` uses neither).
"""

from __future__ import annotations

__all__ = ["DEFAULT_FRACTIONS", "MAX_SAMPLES", "SAMPLES", "STARTS"]

#: Where the measuring inclinometers sit unless told: at the thirds and the tip of every
#: span (:class:`boomkit.sensors.Inclinometers`).
DEFAULT_FRACTIONS = (1.0 / 3.0, 2.0 / 3.0, 1.0)
#: Quasi-random poses the worst-case search samples unless told otherwise
#: (:func:`boomkit.worst.search`).
SAMPLES = 4096
#: Most poses of a worst-case search's sample: a minute of work, and its poses and values
#: in memory.
MAX_SAMPLES = 2_000_000
#: Best poses of the sample the worst-case search refines unless told otherwise.
STARTS = 6
