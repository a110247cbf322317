"""Build boomkit's compiled kernels (everything else is in pyproject.toml).

The kernels (``boomkit/_kernels.c``) are plain C on the buffer protocol: no compiler
flag, header or library beyond Python's own. Floating-point contraction is off, so a
machine with fused multiply-add sums the same products as one without.
"""

import hashlib
from pathlib import Path

from setuptools import Extension, setup

SOURCE = "boomkit/_kernels.c"
# The source's digest, compiled in: boomkit.kernels refuses a build older than its source.
DIGEST = hashlib.sha256((Path(__file__).parent / SOURCE).read_bytes()).hexdigest()[:16]

setup(
    ext_modules=[
        Extension(
            "boomkit._kernels",
            sources=[SOURCE],
            define_macros=[("BOOMKIT_KERNELS_DIGEST", f'"{DIGEST}"')],
            extra_compile_args=["-O2", "-std=c99", "-ffp-contract=off", "-fno-fast-math"],
        )
    ]
)
