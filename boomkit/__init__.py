"""boomkit: static deflection and compensation of booms with long flexible links.

Load a boom described in URDF and ask where its endpoint really is once its links
bend under their own weight and the loads they carry::

    import numpy as np
    import boomkit

    boom = boomkit.load("urdf/boom_24m_3r.urdf")
    state = boom.pose(np.radians([0, 5, -5, 35]))
    print(state.endpoint_rigid, state.endpoint_deflected, state.deviation)

The names below are loaded on first use, so that ``import boomkit`` (and the start of
the ``boomkit`` command, which must answer Ctrl-C from its first instant) does not wait
for numpy and Pinocchio.
"""

from __future__ import annotations

# typing.TYPE_CHECKING without importing typing, which would take a few milliseconds
# before the command's Ctrl-C handler is in place (mypy knows the name).
TYPE_CHECKING = False

__version__ = "0.1.0"

#: Where each public name lives.
_HOMES = {
    "BeamStiffness": "boomkit.beam",
    "CantileverLoad": "boomkit.beam",
    "Boom": "boomkit.boom",
    "load": "boomkit.boom",
    "LinkDeflection": "boomkit.states",
    "PoseState": "boomkit.states",
    "BeamSpec": "boomkit.model",
    "FlexLink": "boomkit.model",
    "Load": "boomkit.model",
    **{
        name: "boomkit.errors"
        for name in (
            "BeamPropertyError",
            "BoomkitError",
            "FileError",
            "FrameNotFound",
            "ImplausibleDeflection",
            "JointLimitError",
            "LinkNotFound",
            "LoadError",
            "MeasurementError",
            "PoseError",
            "SideFileError",
            "SpecError",
            "URDFError",
            "UnreachableTarget",
        )
    },
}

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
    "UnreachableTarget",
    "load",
]

if TYPE_CHECKING:
    from typing import Any

    from boomkit.beam import BeamStiffness, CantileverLoad
    from boomkit.boom import Boom, load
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
        UnreachableTarget,
        URDFError,
    )
    from boomkit.model import BeamSpec, FlexLink, Load
    from boomkit.states import LinkDeflection, PoseState


def __getattr__(name: str) -> Any:
    home = _HOMES.get(name)
    if home is None:
        raise AttributeError(f"module 'boomkit' has no attribute '{name}'")
    from importlib import import_module

    value = getattr(import_module(home), name)
    globals()[name] = value
    return value
