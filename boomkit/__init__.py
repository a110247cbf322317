"""boomkit: static deflection and compensation of booms with long flexible links.

Load a boom described in URDF and ask where its endpoint really is once its links
bend under their own weight and the loads they carry::

    import numpy as np
    import boomkit

    boom = boomkit.load("urdf/boom_24m_3r.urdf")
    state = boom.pose(np.radians([0, 5, -5, 35]))
    print(state.endpoint_rigid, state.endpoint_deflected, state.deviation)

Every name a user needs is here (``dir(boomkit)`` lists them): :func:`load` and
:class:`Boom`, the load case :class:`Load` and its terms (:class:`LineMass`,
:class:`PointMass`, :class:`Wind`, ...), :func:`compensate`, :func:`calibrate`,
:func:`make_urdf`, the results (:class:`PoseState`, :class:`BatchState`,
:class:`Compensation`, :class:`Reach`, :class:`Trajectory`, :class:`StudyArrays`,
:class:`Calibration`, ...), the theories and the errors, all deriving from
:class:`BoomkitError`.

The names are loaded on first use, so that ``import boomkit`` (and the start of the
``boomkit`` command, which must answer Ctrl-C from its first instant) does not wait for
numpy and Pinocchio.
"""

from __future__ import annotations

# typing.TYPE_CHECKING without importing typing, which would take a few milliseconds
# before the command's Ctrl-C handler is in place (mypy knows the name).
TYPE_CHECKING = False

__version__ = "0.1.0"

_ERRORS = (
    "ArgumentError",
    "BeamPropertyError",
    "BoomkitError",
    "FileError",
    "FrameNotFound",
    "ImplausibleDeflection",
    "JointLimitError",
    "LinkNotFound",
    "LoadError",
    "MeasurementError",
    "NotABoomModel",
    "PoseError",
    "SchedulerError",
    "SideFileError",
    "SpecError",
    "URDFError",
    "UnreachableTarget",
)

#: Where each public name lives: its module, or its module and its name there.
_HOMES: dict[str, str | tuple[str, str]] = {
    "BeamStiffness": "boomkit.beam",
    "CantileverLoad": "boomkit.beam",
    "Boom": "boomkit.boom",
    "StudyArrays": "boomkit.boom",
    "load": "boomkit.boom",
    "BatchState": "boomkit.states",
    "LinkDeflection": "boomkit.states",
    "PoseState": "boomkit.states",
    "BeamSpec": "boomkit.model",
    "FlexLink": "boomkit.model",
    "Load": "boomkit.loads",
    **{
        name: "boomkit.loads"
        for name in (
            "Density",
            "LineMass",
            "LoadTerm",
            "Payload",
            "PointForce",
            "PointMass",
            "Site",
            "TipForce",
            "Wind",
        )
    },
    "register_load": ("boomkit.loads", "register"),
    "BatchCompensation": "boomkit.compensation",
    "Compensation": "boomkit.compensation",
    "compensate": "boomkit.compensation",
    "Compensator": "boomkit.compensator",
    "ControlStep": "boomkit.compensator",
    "TargetCompensator": "boomkit.compensator",
    "Reach": "boomkit.targets",
    "Trajectory": "boomkit.targets",
    "Calibration": "boomkit.calibration",
    "Measurements": "boomkit.calibration",
    "Readings": "boomkit.calibration",
    "calibrate": "boomkit.calibration",
    "read_measurements": "boomkit.calibration",
    "read_readings": "boomkit.calibration",
    "BoomSpec": "boomkit.generator",
    "make_urdf": ("boomkit.generator", "write_urdf"),
    "read_spec": "boomkit.generator",
    "Inclinometers": "boomkit.sensors",
    "MonteCarlo": "boomkit.sensors",
    "SensorLayoutError": "boomkit.sensors",
    "Scene": "boomkit.scene",
    "build_scene": "boomkit.scene",
    "GridError": "boomkit.study",
    "StudyWriteError": "boomkit.study",
    "QuantityError": "boomkit.worst",
    "Worst": "boomkit.worst",
    "MissingExtra": "boomkit.extras",
    "DEFAULT_THEORY": "boomkit.theories",
    "THEORIES": "boomkit.theories",
    "Theory": "boomkit.theories",
    "register_theory": "boomkit.theories",
    **{name: "boomkit.errors" for name in _ERRORS},
}

#: Every name above, as a list that tools read (the tests hold the two equal).
__all__ = [
    "DEFAULT_THEORY",
    "THEORIES",
    "ArgumentError",
    "BatchCompensation",
    "BatchState",
    "BeamPropertyError",
    "BeamSpec",
    "BeamStiffness",
    "Boom",
    "BoomSpec",
    "BoomkitError",
    "Calibration",
    "CantileverLoad",
    "Compensation",
    "Compensator",
    "ControlStep",
    "Density",
    "FileError",
    "FlexLink",
    "FrameNotFound",
    "GridError",
    "ImplausibleDeflection",
    "Inclinometers",
    "JointLimitError",
    "LineMass",
    "LinkDeflection",
    "LinkNotFound",
    "Load",
    "LoadError",
    "LoadTerm",
    "MeasurementError",
    "Measurements",
    "MissingExtra",
    "MonteCarlo",
    "NotABoomModel",
    "Payload",
    "PointForce",
    "PointMass",
    "PoseError",
    "PoseState",
    "QuantityError",
    "Reach",
    "Readings",
    "Scene",
    "SchedulerError",
    "SensorLayoutError",
    "SideFileError",
    "Site",
    "SpecError",
    "StudyArrays",
    "StudyWriteError",
    "TargetCompensator",
    "Theory",
    "TipForce",
    "Trajectory",
    "URDFError",
    "UnreachableTarget",
    "Wind",
    "Worst",
    "build_scene",
    "calibrate",
    "compensate",
    "load",
    "make_urdf",
    "read_measurements",
    "read_readings",
    "read_spec",
    "register_load",
    "register_theory",
]

if TYPE_CHECKING:
    from typing import Any

    from boomkit.beam import BeamStiffness, CantileverLoad
    from boomkit.boom import Boom, StudyArrays, load
    from boomkit.calibration import (
        Calibration,
        Measurements,
        Readings,
        calibrate,
        read_measurements,
        read_readings,
    )
    from boomkit.compensation import BatchCompensation, Compensation, compensate
    from boomkit.compensator import Compensator, ControlStep, TargetCompensator
    from boomkit.errors import (
        ArgumentError,
        BeamPropertyError,
        BoomkitError,
        FileError,
        FrameNotFound,
        ImplausibleDeflection,
        JointLimitError,
        LinkNotFound,
        LoadError,
        MeasurementError,
        NotABoomModel,
        PoseError,
        SchedulerError,
        SideFileError,
        SpecError,
        UnreachableTarget,
        URDFError,
    )
    from boomkit.extras import MissingExtra
    from boomkit.generator import BoomSpec, read_spec
    from boomkit.generator import write_urdf as make_urdf
    from boomkit.loads import (
        Density,
        LineMass,
        Load,
        LoadTerm,
        Payload,
        PointForce,
        PointMass,
        Site,
        TipForce,
        Wind,
    )
    from boomkit.loads import register as register_load
    from boomkit.model import BeamSpec, FlexLink
    from boomkit.scene import Scene, build_scene
    from boomkit.sensors import Inclinometers, MonteCarlo, SensorLayoutError
    from boomkit.states import BatchState, LinkDeflection, PoseState
    from boomkit.study import GridError, StudyWriteError
    from boomkit.targets import Reach, Trajectory
    from boomkit.theories import DEFAULT_THEORY, THEORIES, Theory, register_theory
    from boomkit.worst import QuantityError, Worst


def __getattr__(name: str) -> Any:
    home = _HOMES.get(name)
    if home is None:
        raise AttributeError(f"module 'boomkit' has no attribute '{name}'")
    module, attribute = (home, name) if isinstance(home, str) else home
    from importlib import import_module

    value = getattr(import_module(module), attribute)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return list(__all__)
