"""Build boomkit's compiled kernels (everything else is in pyproject.toml).

Every ``boomkit/_NAME.c`` is the extension module ``boomkit._NAME``: plain C on the
buffer protocol, sharing ``boomkit/_kernels.h``, with no header or library beyond
Python's own. Floating-point contraction is off, so a machine with fused multiply-add
sums the same products as one without. Each module carries the digest of its sources;
``boomkit.kernels`` refuses a build older than its source.
"""

import hashlib
from pathlib import Path

from setuptools import Extension, setup

HERE = Path(__file__).parent
SHARED = "boomkit/_kernels.h"


def digest(source: str) -> str:
    """The first 16 hex digits of the SHA-256 of a module's source and the shared header."""
    text = (HERE / source).read_bytes() + (HERE / SHARED).read_bytes()
    return hashlib.sha256(text).hexdigest()[:16]


setup(
    ext_modules=[
        Extension(
            f"boomkit.{path.stem}",
            sources=[f"boomkit/{path.name}"],
            depends=[SHARED],
            define_macros=[("BOOMKIT_KERNELS_DIGEST", f'"{digest(f"boomkit/{path.name}")}"')],
            extra_compile_args=["-O2", "-std=c99", "-ffp-contract=off", "-fno-fast-math"],
        )
        for path in sorted((HERE / "boomkit").glob("_*.c"))
    ]
)
