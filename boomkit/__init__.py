"""boomkit: static deflection and compensation of booms with long flexible links.

Load a boom described in URDF and ask where its endpoint really is once its links
bend under their own weight and the loads they carry::

    import numpy as np
    import boomkit

    boom = boomkit.load("urdf/boom_24m_3r.urdf")
    state = boom.pose(np.radians([0, 5, -5, 35]))
    print(state.endpoint_rigid, state.endpoint_deflected, state.deviation)
"""

from boomkit.beam import BeamStiffness, CantileverLoad
from boomkit.boom import Boom, load
from boomkit.deflection import LinkDeflection, PoseState
from boomkit.errors import (
    BeamPropertyError,
    BoomkitError,
    FileError,
    FrameNotFound,
    ImplausibleDeflection,
    JointLimitError,
    LinkNotFound,
    LoadError,
    MeasurementError,
    PoseError,
    SideFileError,
    SpecError,
    URDFError,
)
from boomkit.model import BeamSpec, FlexLink, Load

__version__ = "0.1.0"

__all__ = [
    "BeamPropertyError",
    "BeamSpec",
    "BeamStiffness",
    "Boom",
    "BoomkitError",
    "CantileverLoad",
    "FileError",
    "FlexLink",
    "FrameNotFound",
    "ImplausibleDeflection",
    "JointLimitError",
    "LinkDeflection",
    "LinkNotFound",
    "Load",
    "LoadError",
    "MeasurementError",
    "PoseError",
    "PoseState",
    "SideFileError",
    "SpecError",
    "URDFError",
    "load",
]
