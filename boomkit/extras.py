"""Optional dependencies: each named by the extra that installs it.

The core install (``pip install boomkit``) is what ``info``, ``pose``, ``sensors``,
``reach``, ``path``, ``study`` to CSV, ``make-urdf`` and ``calibrate`` need. The rest
comes as extras, and a command that needs a missing one says which in one line.
"""

from __future__ import annotations

import importlib
from types import ModuleType

from boomkit.errors import BoomkitError

__all__ = ["EXTRAS", "MissingExtra", "need"]

#: module: (extra, what it is for).
EXTRAS = {
    "meshcat": ("viewer", "the 3-D viewer (boomkit view)"),
    "playwright": ("png", "pictures of the viewer (view --png)"),
    "matplotlib": ("plots", "figures (--plots)"),
    "distributed": ("dask", "studies on a Dask cluster (--scheduler, client=)"),
    "pyarrow": ("parquet", "Parquet output (-o FILE.parquet)"),
    "pyarrow.parquet": ("parquet", "Parquet output (-o FILE.parquet)"),
}


class MissingExtra(BoomkitError):
    """An optional dependency is not installed."""

    def __init__(self, module: str) -> None:
        self.module = module
        self.extra, what = EXTRAS[module]
        super().__init__(
            f"{what} needs {module}, which is not installed: pip install 'boomkit[{self.extra}]'"
        )


def need(module: str) -> ModuleType:
    """Import an optional dependency, or raise :class:`MissingExtra` naming its extra."""
    try:
        return importlib.import_module(module)
    except ImportError:
        raise MissingExtra(module) from None
