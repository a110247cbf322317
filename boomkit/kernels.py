"""boomkit's compiled kernels (``boomkit/_NAME.c``), checked against their sources.

The C extensions are built when boomkit is installed (``setup.py``). In a source checkout
a build can fall behind its source: then importing boomkit fails at once, saying how to
rebuild, rather than running kernels that are no longer the code beside them.
"""

from __future__ import annotations

import hashlib
import importlib
from pathlib import Path
from types import ModuleType

from boomkit.errors import BoomkitError

__all__ = ["checked"]

_HERE = Path(__file__).parent
_SHARED = _HERE / "_kernels.h"


def checked(name: str) -> ModuleType:
    """The compiled module ``boomkit.NAME``, refused if not built or older than its source.

    Raises:
        BoomkitError: it is not built, or was built from another source.
    """
    try:
        module = importlib.import_module(f"boomkit.{name}")
    except ImportError as exc:
        raise BoomkitError(
            f"boomkit's compiled kernels (boomkit.{name}) are not built; install boomkit "
            "with pip (`pip install -e .` in a checkout), which compiles them"
        ) from exc
    source = _HERE / f"{name}.c"
    if source.is_file() and _SHARED.is_file():
        digest = hashlib.sha256(source.read_bytes() + _SHARED.read_bytes()).hexdigest()[:16]
        if digest != module.DIGEST:
            raise BoomkitError(
                f"boomkit's compiled kernels ({module.__file__}) are older than {source}; "
                "rebuild them: `pip install -e .` in the checkout (scripts/test.sh does it)"
            )
    return module
