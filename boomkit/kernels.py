"""boomkit's compiled kernels (``boomkit/_kernels.c``), checked against their source.

The C extension is built when boomkit is installed (``setup.py``). In a source checkout
the build can fall behind its source: then importing boomkit fails at once, saying how
to rebuild, rather than running kernels that no longer are the code beside them.
"""

from __future__ import annotations

import hashlib
from pathlib import Path

from boomkit.errors import BoomkitError

try:
    from boomkit import _kernels
except ImportError as exc:  # pragma: no cover - a broken install
    raise BoomkitError(
        "boomkit's compiled kernels are not built; install boomkit with pip "
        "(`pip install -e .` in a checkout), which compiles boomkit/_kernels.c"
    ) from exc

__all__ = ["kernels"]

_SOURCE = Path(__file__).with_name("_kernels.c")
if _SOURCE.is_file():
    _digest = hashlib.sha256(_SOURCE.read_bytes()).hexdigest()[:16]
    if _digest != _kernels.DIGEST:
        raise BoomkitError(
            f"boomkit's compiled kernels ({_kernels.__file__}) are older than {_SOURCE}; "
            "rebuild them: `pip install -e .` in the checkout (scripts/test.sh does it)"
        )

#: The extension module itself.
kernels = _kernels
