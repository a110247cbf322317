"""Numbers as people write them in files and on the command line — and nothing else.

Python's ``float()`` also takes ``1_0`` (ten) and ``2_28e8``: a digit-group separator
that no spreadsheet or URDF means, and that turns a typo into a plausible wrong number.
:func:`decimal` takes only decimal notation (``12``, ``-0.5``, ``2.28e8``, ``.5``) and
``inf``/``nan`` spelled out.
"""

from __future__ import annotations

import re

__all__ = ["decimal"]

_DECIMAL = re.compile(
    r"^\s*[+-]?(?:(?:\d+(?:\.\d*)?|\.\d+)(?:[eE][+-]?\d+)?|inf(?:inity)?|nan)\s*$", re.IGNORECASE
)
#: What argparse should take for a negative number rather than an option (-1e7 and -inf
#: included: the option's own check then says whether it may be infinite).
NEGATIVE = re.compile(
    r"^-(?:(?:\d+(?:\.\d*)?|\.\d+)(?:[eE][+-]?\d+)?|inf|infinity|nan)$", re.IGNORECASE
)


def decimal(text: str) -> float:
    """The number written in ``text``, in decimal notation only.

    Raises:
        ValueError: ``text`` is not a decimal number.
    """
    if not isinstance(text, str) or not _DECIMAL.match(text):
        raise ValueError(f"'{text}' is not a decimal number")
    return float(text)
