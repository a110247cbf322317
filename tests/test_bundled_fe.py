"""The bundled booms — tapered, cylinder-driven, compliant — against the OpenSees frame.

The judge of issue 19: the 36 m and 52 m booms as bundled (tapered boxes written as
stations, boom 1 driven by a cylinder, the knuckles compliant through their linkages)
at extended, raised and folded poses, still and in wind: boomkit's deviation vector,
cylinder force and largest stress of every link within 0.2 % of the linear FE in linear
theory (every stiffness — the links', the cylinder's, the joints' — 1000 times higher,
where the two theories coincide: at the true stiffness boomkit's finite rotations of the
bent chain differ from a linear FE by about 0.5 %), and of the corotational FE in second
order at the true stiffness.
"""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np
import pytest

import boomkit

fe_opensees = pytest.importorskip(
    "fe_opensees", reason="OpenSeesPy needs Debian's libblas3 and liblapack3"
)

ROOT = Path(__file__).resolve().parents[1]
#: Elements per link: each takes the stations' properties at its midpoint.
ELEMENTS = 48
#: Poses [°], the slew at 0 (the FE peer releases joints about base-frame axes).
POSES = {
    "boom_36m_4r": {
        "extended": (0, 5, -5, -5, -5),
        "raised": (0, 60, -40, -30, -20),
        "folded": (0, 80, -120, -100, -60),
    },
    "boom_52m_5rz": {
        "extended": (0, 5, -5, 5, -5, -5),
        "raised": (0, 60, -40, 20, -30, -20),
        "folded": (0, 80, -120, 90, -100, -60),
    },
}
LOADS = {
    "still": boomkit.Load(line_mass=29.5),
    "wind": boomkit.Load(line_mass=29.5, wind_pressure=250.0, wind_direction=(0.0, 1.0, 0.0)),
}
CASES = [(b, p, w) for b in POSES for p in POSES[b] for w in LOADS]
#: Relative tolerance of the deviation vector, the cylinder forces and the stresses.
TOLERANCE = 2e-3


def _boom(tmp_path: Path, name: str, stiffer: float, rigid: bool = False) -> boomkit.Boom:
    """A bundled boom, every stiffness (stations, cylinders, joints) times ``stiffer``.

    With ``rigid``, its cylinder rigid and its knuckles held by moments (no compliance).
    """
    text = (ROOT / "urdf" / f"{name}.urdf").read_text()
    if rigid:
        text = re.sub(r"\s*<compliance [^>]*/>", "", text)
        text = re.sub(r'(<cylinder [^>]*?) stiffness="[^"]*"', r"\1", text)
        assert "<compliance" not in text and "<cylinder" in text
    if stiffer != 1.0:
        text = re.sub(
            r'\b(EI|EI_lateral|EA|GJ|stiffness|k)="([^"]+)"',
            lambda m: f'{m.group(1)}="{float(m.group(2)) * stiffer!r}"',
            text,
        )
    path = tmp_path / f"{name}.urdf"
    path.write_text(text)
    return boomkit.load(path)


def _check(boom: boomkit.Boom, q: np.ndarray, load: boomkit.Load, theory: str) -> None:
    corotational = theory == "second-order"
    state = boom.pose(q, load=load, theory=theory)
    fe = fe_opensees.opensees_solve(boom, q, load, ELEMENTS, corotational=corotational)
    miss = np.linalg.norm(state.deviation_vector - fe.displacement)
    assert miss < TOLERANCE * np.linalg.norm(fe.displacement), miss
    assert state.cylinders
    for c in state.cylinders:
        assert c.force == pytest.approx(fe.cylinder_forces[c.joint], rel=TOLERANCE)
    stresses = fe_opensees.opensees_max_stress(boom, q, load, ELEMENTS, corotational=corotational)
    for link in state.links:
        assert link.max_stress == pytest.approx(stresses[link.name][0], rel=TOLERANCE), link.name


@pytest.mark.parametrize(("name", "pose", "load"), CASES)
def test_linear_theory_matches_the_linear_fe(tmp_path, name, pose, load):
    """Linear theory, every stiffness 1000 times higher: within 0.2 % of the linear FE."""
    boom = _boom(tmp_path, name, 1000.0)
    _check(boom, np.radians(POSES[name][pose]), LOADS[load], "linear")


@pytest.mark.parametrize(("name", "pose", "load"), CASES)
def test_second_order_matches_the_corotational_fe(tmp_path, name, pose, load):
    """Second order at the true stiffness: within 0.2 % of the corotational FE."""
    boom = _boom(tmp_path, name, 1.0)
    _check(boom, np.radians(POSES[name][pose]), LOADS[load], "second-order")


def test_the_bundled_booms_are_tapered_driven_and_compliant():
    """What the judge above judges: stations, a cylinder, compliant joints, W and f_y."""
    for name in POSES:
        boom = boomkit.load(ROOT / "urdf" / f"{name}.urdf")
        model = boom.boom_model
        assert [c.joint for c in model.cylinders] == ["j1"]
        assert [c.joint for c in model.compliances] == [
            f"j{k}" for k in range(2, len(POSES[name]["extended"]))
        ]
        for link in model.flex_links:
            assert link.spec.tapered("EI") and link.spec.tapered("W") and link.spec.f_y == 7e8


@pytest.mark.parametrize("theory", ["linear", "second-order"])
@pytest.mark.parametrize("pose", ["extended", "raised", "folded"])
def test_a_rigid_cylinder_on_the_tapered_boom_matches_the_fe(tmp_path, theory, pose):
    """The tapered 36 m boom with its cylinder rigid: linear (×1000) and second order."""
    name = "boom_36m_4r"
    boom = _boom(tmp_path, name, 1000.0 if theory == "linear" else 1.0, rigid=True)
    assert boom.boom_model.cylinders[0].stiffness == np.inf
    _check(boom, np.radians(POSES[name][pose]), LOADS["wind"], theory)
