"""A tapered boom against the OpenSees frame model with the stations' properties."""

from __future__ import annotations

import re

import numpy as np
import pytest

import boomkit
from boomkit.generator import read_spec, urdf_text

fe_opensees = pytest.importorskip(
    "fe_opensees", reason="OpenSeesPy needs Debian's libblas3 and liblapack3"
)

#: Elements per link: each takes the stations' properties at its midpoint.
ELEMENTS = 64

SPEC = """
name = "tapered"
[[section]]
name = "boom1"
length = 9.5
material = { E = 2.06e11, density = 7850 }
box = { height = [1.10, 0.80], width = [0.60, 0.50], web = 0.010, flange = [0.015, 0.010] }
line_mass = 25
range_deg = [-5, 90]
[[section]]
name = "boom2"
length = 8.5
material = { E = 2.06e11, density = 7850 }
box = { height = [0.80, 0.55], width = 0.45, web = [0.008, 0.006], flange = 0.010 }
line_mass = 25
[[section]]
name = "boom3"
length = 7.5
material = { E = 2.06e11, density = 7850 }
box = { height = [0.55, 0.35], width = [0.40, 0.30], web = 0.006, flange = [0.009, 0.006] }
line_mass = 25
[end_hose]
mass = 150
length = 3
"""

POSES = {
    "extended": (0, 5, -3, -2),
    "raised": (0, 60, -30, -20),
    "folded": (0, 75, -160, -160),
}


def _boom(tmp_path, stiffer: float) -> boomkit.Boom:
    """The tapered boom make-urdf writes, its stiffnesses (every station's) times ``stiffer``."""
    path = tmp_path / "tapered.toml"
    path.write_text(SPEC)
    text = urdf_text(read_spec(path))
    text = re.sub(
        r'\b(EI|EI_lateral|EA|GJ)="([^"]+)"',
        lambda m: f'{m.group(1)}="{float(m.group(2)) * stiffer!r}"',
        text,
    )
    out = tmp_path / "tapered.urdf"
    out.write_text(text)
    return boomkit.load(out)


@pytest.mark.parametrize("pose", sorted(POSES))
@pytest.mark.parametrize(
    "load", [boomkit.Load(), boomkit.Load(wind_pressure=250, payload=100)], ids=["own", "wind"]
)
def test_tapered_boom_matches_linear_fe_within_two_permille(tmp_path, pose, load):
    """Linear theory against the linear FE, booms 1000× stiffer (no finite-rotation gap)."""
    boom = _boom(tmp_path, 1000.0)
    q = np.radians(POSES[pose])
    fe = fe_opensees.opensees_endpoint_displacement(boom, q, load, ELEMENTS)
    got = boom.pose(q, load=load).deviation_vector
    assert np.linalg.norm(got - fe) < 2e-3 * np.linalg.norm(fe), (got, fe)


@pytest.mark.parametrize("pose", sorted(POSES))
def test_tapered_boom_second_order_matches_corotational_fe(tmp_path, pose):
    """Second order at real stiffness against the corotational FE, in 10 Newton load steps."""
    boom = _boom(tmp_path, 1.0)
    q, load = np.radians(POSES[pose]), boomkit.Load(line_mass=29.5)
    fe = fe_opensees.opensees_endpoint_displacement(boom, q, load, ELEMENTS, corotational=True)
    got = boom.pose(q, load=load, theory="second-order").deviation_vector
    assert np.linalg.norm(got - fe) < max(2e-3 * np.linalg.norm(fe), 2e-4), (got, fe)
