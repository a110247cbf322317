"""Exceptions raised by boomkit.

Every error that user input can cause derives from :class:`BoomkitError`, carries
the data it is about, and says in its message what would have been valid. The
command line turns any of them into one line on stderr and exit status 2.
"""

from __future__ import annotations

from collections.abc import Sequence


class BoomkitError(Exception):
    """Base class of every error boomkit raises for bad input."""


class FileError(BoomkitError):
    """An input file is missing, unreadable or malformed; the message starts with its path."""

    def __init__(self, path: str, reason: str) -> None:
        self.path = path
        self.reason = reason
        super().__init__(f"{path}: {reason}")


class URDFError(FileError):
    """A URDF file is missing, unreadable or malformed."""


class BeamPropertyError(BoomkitError):
    """A ``<beam>`` element or side-file entry has a missing or invalid property."""

    def __init__(self, link: str, reason: str, source: str = "") -> None:
        self.link = link
        self.reason = reason
        self.source = source
        where = f"{source}: " if source else ""
        super().__init__(f"{where}beam of link '{link}': {reason}")


class SideFileError(FileError):
    """A ``--beams`` TOML side file is missing or malformed."""


class MeasurementError(FileError):
    """A measurement CSV is missing or malformed."""


class ReadingUnitError(MeasurementError):
    """An inclinometer column that no plausible boom could read: a likely unit slip.

    Attributes:
        column: the column, ``LINK_gammaJ_deg``.
        factor: its readings over what a bent boom could read or the starting model
            gives at its poses (``nan`` when judged against the bound alone).
    """

    def __init__(self, path: str, column: str, factor: float, reason: str) -> None:
        self.column = column
        self.factor = factor
        super().__init__(path, f"column {column}: {reason}")


class SpecError(FileError):
    """A boom spec is malformed; the message names the key."""

    def __init__(self, path: str, key: str, reason: str) -> None:
        self.key = key
        super().__init__(path, f"'{key}': {reason}")


def _listing(names: Sequence[str], limit: int = 30) -> str:
    shown = ", ".join(names[:limit])
    return shown + (f", ... ({len(names)} in all)" if len(names) > limit else "")


class NotABoomModel(BoomkitError, TypeError):
    """:class:`boomkit.Boom` was given something other than a loaded model."""


class LinkNotFound(BoomkitError):
    """A link name does not exist in the model."""

    def __init__(self, name: str, available: Sequence[str], source: str = "") -> None:
        self.name = name
        self.available = list(available)
        where = f"{source}: " if source else ""
        super().__init__(
            f"{where}no link named '{name}' in the model; links are: {_listing(self.available)}"
        )


class FrameNotFound(BoomkitError):
    """A frame name does not exist in the model."""

    def __init__(self, name: str, available: Sequence[str]) -> None:
        self.name = name
        self.available = list(available)
        super().__init__(
            f"no frame named '{name}' in the model; frames are: {_listing(self.available)}"
        )


class PoseError(BoomkitError):
    """A joint configuration is malformed (wrong length, NaN, infinite)."""


class JointLimitError(PoseError):
    """A joint value lies outside its range."""

    #: What the message advises unless told otherwise.
    ADVICE = "pass allow_outside_limits (--allow-outside-limits) to evaluate it anyway"

    def __init__(
        self, joint: str, value: float, lower: float, upper: float, advice: str = ADVICE
    ) -> None:
        self.joint = joint
        self.value = value
        self.lower = lower
        self.upper = upper
        super().__init__(
            f"joint '{joint}' = {value:.6g} rad ({value * 57.29577951308232:.4g} deg) is outside "
            f"its range [{lower:.6g}, {upper:.6g}] rad "
            f"([{lower * 57.29577951308232:.4g}, {upper * 57.29577951308232:.4g}] deg); {advice}"
        )


class LoadError(BoomkitError):
    """A load case is invalid (negative mass, density without section area, ...)."""


class ImplausibleDeflection(BoomkitError):
    """A deflection so large against the boom that a unit slip is likelier than a boom."""

    def __reduce__(self) -> tuple:
        # Pickled by its data, so that it comes back whole from a worker process.
        return (type(self), (self.deviation, self.length, self.rotation, self.pose))

    def __init__(self, deviation: float, length: float, rotation: float, pose: int = 0) -> None:
        self.deviation = deviation
        self.length = length
        self.rotation = rotation
        self.pose = pose
        super().__init__(
            f"pose {pose}: the endpoint deviates {deviation:.4g} m, "
            f"{100 * deviation / length:.3g} % of the boom's {length:.4g} m (a link's own tip "
            f"turns {rotation:.3g} rad): far beyond small-deflection statics, and likelier a unit "
            "slip (EI in N·mm², a density in g/cm³ or t/m³ where kg/m³ is meant) than a "
            "boom; check the units, or pass "
            "allow_large_deflection (--allow-large-deflection) to compute it anyway"
        )


class UnreachableTarget(BoomkitError):
    """No joint values within the ranges put the endpoint on a target."""

    def __init__(
        self,
        target: Sequence[float],
        nearest: Sequence[float],
        distance: float,
        pitch_error: float = 0.0,
        what: str = "the deflected boom",
    ) -> None:
        self.target = tuple(float(v) for v in target)
        self.nearest = tuple(float(v) for v in nearest)
        self.distance = float(distance)
        self.pitch_error = float(pitch_error)
        # The distance is flat along the workspace's edge, so the nearest point is known
        # to about a micrometre there: less is written as 0 (and never as −0).
        where = ", ".join(f"{round(v, 6) + 0.0:.6g}" for v in self.nearest)
        aim = ", ".join(f"{round(v, 9) + 0.0:.6g}" for v in self.target)
        pitch = (
            f" and its pitch off by {self.pitch_error * 57.29577951308232:.3g} deg"
            if self.pitch_error > 1e-6
            else ""
        )
        super().__init__(
            f"target ({aim}) m is out of reach of {what} within the joint ranges: the nearest "
            f"reachable point is ({where}) m, {self.distance:.4g} m away{pitch}; give a target "
            "inside the workspace (or another pitch)"
        )


class SchedulerError(BoomkitError):
    """A Dask scheduler's address is malformed, or nothing there answers as a scheduler.

    Attributes:
        address: the address as given.
        reason: what is wrong, and what would be right (the whole message).
    """

    def __init__(self, address: str, reason: str) -> None:
        self.address = address
        self.reason = reason
        super().__init__(reason)


class ArgumentError(BoomkitError, TypeError, ValueError):
    """An argument of the Python API has the wrong type or value.

    Also a ``TypeError`` and a ``ValueError``, so that code catching either still works.

    Attributes:
        argument: the argument's name (``chunk``, ``load``, ...).
        given: what was given.
        expected: what would be right, in words.
        where: the function or method (``Boom.study``).
    """

    def __reduce__(self) -> tuple:
        # Pickled by its message's data (what was given may not pickle), so that it comes
        # back whole from a worker process.
        return (type(self), (self.argument, None, self.expected, self.where, self.shown))

    def __init__(
        self, argument: str, given: object, expected: str, where: str = "", shown: str = ""
    ) -> None:
        self.argument = argument
        self.given = given
        self.expected = expected
        self.where = where
        if not shown:
            try:
                shown = repr(given)
            except Exception:  # noqa: BLE001 -- an object whose repr fails is still named
                shown = f"<{type(given).__name__}>"
            shown = " ".join(shown.split())
            shown = shown if len(shown) <= 60 else shown[:57] + "..."
            if not shown.startswith("<") and given is not None:
                shown += f" ({type(given).__name__})"
        self.shown = shown
        head = f"{where}: " if where else ""
        super().__init__(f"{head}{argument}={shown}: {argument} must be {expected}")
