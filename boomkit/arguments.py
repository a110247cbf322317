"""Checks of the Python API's arguments: each refuses with an :class:`ArgumentError`.

Every public entry point (:func:`boomkit.load`, :class:`boomkit.Boom` and its methods,
:func:`boomkit.compensate`, :func:`boomkit.calibrate`, ...) passes its arguments
through these before any work, so that a wrong type or value is a
:class:`~boomkit.errors.BoomkitError` naming the argument and what would be right —
not a ``TypeError`` or ``AttributeError`` from deep inside numpy or Pinocchio.
:class:`ArgumentError` is a ``TypeError`` and a ``ValueError`` too, so code that caught
those still works.
"""

from __future__ import annotations

import math
import numbers
import os
from collections.abc import Iterable, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from boomkit.errors import ArgumentError

__all__ = [
    "ArgumentError",
    "array",
    "choice",
    "count",
    "flag",
    "frame",
    "load_case",
    "name",
    "names",
    "optional_path",
    "path",
    "positive",
    "scheduler",
    "theory",
]


def path(value: object, argument: str, where: str) -> Path:
    """``value`` as a file path: a ``str`` or an ``os.PathLike`` of one (not bytes)."""
    if isinstance(value, str | os.PathLike) and not isinstance(value, bytes):
        text = os.fspath(value)
        if isinstance(text, str) and text and "\0" not in text:
            return Path(text)
    raise ArgumentError(argument, value, "a file path (a str or pathlib.Path)", where)


def optional_path(value: object, argument: str, where: str) -> Path | None:
    """``value`` as a file path, or ``None``."""
    if value is None:
        return None
    try:
        return path(value, argument, where)
    except ArgumentError:
        raise ArgumentError(
            argument, value, "a file path (a str or pathlib.Path) or None", where
        ) from None


def flag(value: object, argument: str, where: str) -> bool:
    """``value`` as a bool (``True``/``False``, or numpy's)."""
    if isinstance(value, bool | np.bool_):
        return bool(value)
    raise ArgumentError(argument, value, "True or False", where)


def count(value: object, argument: str, where: str, minimum: int = 1) -> int:
    """``value`` as a whole number ≥ ``minimum`` (a bool or a float is no count)."""
    if isinstance(value, numbers.Integral) and not isinstance(value, bool | np.bool_):
        if int(value) >= minimum:
            return int(value)
    raise ArgumentError(argument, value, f"a whole number ≥ {minimum}", where)


def positive(value: object, argument: str, where: str, unit: str, optional: bool = False) -> Any:
    """``value`` as a finite number > 0 in ``unit`` (``None`` if ``optional``)."""
    if value is None and optional:
        return None
    if isinstance(value, numbers.Real) and not isinstance(value, bool | np.bool_):
        v = float(value)
        if math.isfinite(v) and v > 0:
            return v
    return _refuse(argument, value, f"a finite number > 0 [{unit}]", where, optional)


def choice(value: object, argument: str, choices: Sequence[str], where: str) -> str:
    """``value`` as one of ``choices``."""
    if isinstance(value, str) and value in choices:
        return value
    raise ArgumentError(argument, value, f"one of {', '.join(map(repr, choices))}", where)


def name(value: object, argument: str, where: str, optional: bool = False) -> Any:
    """``value`` as a non-empty name (a ``str``; ``None`` if ``optional``)."""
    if value is None and optional:
        return None
    if isinstance(value, str) and value:
        return value
    return _refuse(argument, value, "a name (a non-empty str)", where, optional)


def names(
    value: object, argument: str, where: str, choices: Sequence[str] | None = None
) -> tuple[str, ...]:
    """``value`` as a sequence of names (each one of ``choices`` if given); not one str."""
    expected = "a list of " + (
        f"names among {', '.join(map(repr, choices))}" if choices else "names"
    )
    if isinstance(value, str | bytes) or not isinstance(value, Iterable):
        raise ArgumentError(argument, value, expected, where)
    out = tuple(value)
    if not all(isinstance(v, str) and (choices is None or v in choices) for v in out):
        raise ArgumentError(argument, value, expected, where)
    return out


def frame(value: object, where: str) -> str | None:
    """An endpoint frame: a frame's name, or ``None`` for the boom's default."""
    out: str | None = name(value, "frame", where, optional=True)
    return out


def load_case(value: object, where: str) -> Any:
    """A load case: a :class:`boomkit.Load`, or ``None`` for the URDF's masses alone."""
    from boomkit.loads import Load

    if value is None or isinstance(value, Load):
        return value
    hint = (
        f"; make one, e.g. boomkit.Load(payload=200.0), not the {value!r}"
        if isinstance(value, str)
        else ""
    )
    raise ArgumentError("load", value, f"a boomkit.Load or None{hint}", where)


def array(
    value: object,
    argument: str,
    where: str,
    shape: Sequence[int | None],
    unit: str,
    finite: bool = True,
) -> np.ndarray:
    """``value`` as a float array of ``shape`` (``None``: any size there), finite.

    A shape's description names the sizes, e.g. ``(m, 4)`` where 4 is the joints'.
    """
    described = "(" + ", ".join("m" if s is None else str(s) for s in shape) + ")"
    if isinstance(value, str | bytes) or value is None:
        raise ArgumentError(argument, value, f"an array of numbers {described} [{unit}]", where)
    try:
        out = np.asarray(value, dtype=float)
    except (TypeError, ValueError, OverflowError):
        raise ArgumentError(
            argument, value, f"an array of numbers {described} [{unit}]", where
        ) from None
    sizes = zip(shape, out.shape, strict=False)
    if out.ndim != len(shape) or any(s is not None and s != n for s, n in sizes):
        raise ArgumentError(
            argument,
            value,
            f"an array {described} [{unit}]",
            where,
            f"<array of shape {out.shape}>",
        )
    if finite and not np.isfinite(out).all():
        bad = int((~np.isfinite(out)).sum())
        raise ArgumentError(
            argument, value, f"finite numbers [{unit}]", where, f"<array with {bad} NaN or inf>"
        )
    return out


def theory(value: object, where: str) -> str:
    """A theory's name: one of the registered theories (``linear``, ``second-order``)."""
    from boomkit.theories import THEORIES

    if isinstance(value, str) and value in THEORIES:
        return value
    raise ArgumentError("theory", value, " or ".join(THEORIES), where)


def scheduler(value: object, where: str) -> Any:
    """A Dask scheduler: ``None``, its address ``tcp://HOST:PORT``, or a ``distributed.Client``."""
    if value is None or isinstance(value, str):
        return value
    try:
        import distributed
    except ImportError:
        distributed = None  # type: ignore[assignment]
    if distributed is not None and isinstance(value, distributed.Client):
        return value
    raise ArgumentError(
        "client", value, "None, a scheduler's address 'tcp://HOST:PORT' or a distributed.Client",
        where,
    )  # fmt: skip


def _refuse(argument: str, value: object, expected: str, where: str, optional: bool) -> Any:
    raise ArgumentError(argument, value, expected + (" or None" if optional else ""), where)
