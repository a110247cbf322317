"""Test copies of the bundled booms with section moduli and a yield strength added.

``make-urdf`` writing ``W``, ``W_lateral`` and ``f_y`` is another part of issue 19; the
stress tests write them here: each modulus from the link's ``EI`` (E = 2.06e11 Pa) and
its visual box, W = I / (h/2) with h the box's depth in the luffing plane (along the
link's local z, the URDFs' luffing axes being y) and W_lateral = I_lateral / (b/2).
"""

from __future__ import annotations

import re
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
E = 2.06e11  # [Pa], as the URDFs' comments give
F_Y = 700e6  # [Pa], a high-strength structural steel (S700MC) as pump booms use


def stressed_urdf(
    folder: Path,
    name: str = "boom_24m_3r.urdf",
    f_y: float | None = F_Y,
    lateral: bool = True,
) -> Path:
    """A copy of a bundled URDF in ``folder`` whose ``<beam>`` elements give W (and more)."""
    text = (ROOT / "urdf" / name).read_text(encoding="utf-8")

    def add(match: re.Match[str]) -> str:
        link = match.group(0)
        box = re.search(r'<box size="([^"]+)"', link)
        beam = re.search(r'<beam EI="([^"]+)" EI_lateral="([^"]+)"', link)
        if box is None or beam is None:
            return link
        _, width, height = (float(v) for v in box.group(1).split())
        EI, EI_lat = float(beam.group(1)), float(beam.group(2))
        extra = f' W="{EI / E / (height / 2):.6g}"'
        if lateral:
            extra += f' W_lateral="{EI_lat / E / (width / 2):.6g}"'
        if f_y is not None:
            extra += f' f_y="{f_y:.6g}"'
        return link.replace("<beam ", "<beam" + extra + " ", 1)

    text = re.sub(r"<link name=.*?</link>", add, text, flags=re.S)
    out = folder / name
    out.write_text(text, encoding="utf-8")
    return out
