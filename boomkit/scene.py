"""Display geometry: the rigid, deflected and compensated boom, exaggerated for the eye.

A deflection of 0.18 m on a 24 m boom is invisible at true scale. Every displacement
from the rigid shape at the target angles — deflection and compensation alike — is
multiplied by the exaggeration K: a point p of the bent boom is drawn at
p_r + K (p − p_r), p_r the same material point of the rigid boom at the target, and
an orientation R at exp(K log(R R_rᵀ)) R_r. K = 1 is true scale. The numbers that go
with a scene (deviation, residual) are always the true ones.

This module computes; :mod:`boomkit.viewer` only places what it computes.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from numbers import Real

import numpy as np
import pinocchio as pin

from boomkit.boom import Boom
from boomkit.compensation import Compensation
from boomkit.errors import ArgumentError, BoomkitError
from boomkit.model import Load
from boomkit.states import DEFAULT_THEORY, PoseState

__all__ = [
    "COLORS",
    "BentLink",
    "Overlay",
    "Scene",
    "build_scene",
    "exaggerate",
    "screen_axes",
]

#: Overlay and marker colours (0xRRGGBB).
COLORS = {"rigid": 0x8C8C8C, "deflected": 0xD62728, "compensated": 0x2CA02C, "target": 0x1F5FD0}
#: Largest display factor: beyond it a bent boom is drawn off the screen, or as NaNs.
MAX_EXAGGERATION = 1e4
#: Where the viewer's camera can stand (see :func:`build_scene`).
VIEWS = ("auto", "side", "front", "top")
#: The top view's camera elevation above the horizon [deg].
TOP_ELEVATION = 80.0
#: Segments drawn per flexible link.
SEGMENTS = 24


def exaggerate(rigid: np.ndarray, actual: np.ndarray, k: float) -> np.ndarray:
    """Placements (n, 4, 4) moved K times as far from ``rigid`` as ``actual`` is."""
    out = np.array(rigid, dtype=float, copy=True)
    out[:, :3, 3] = rigid[:, :3, 3] + k * (actual[:, :3, 3] - rigid[:, :3, 3])
    for i in range(out.shape[0]):
        turn = actual[i, :3, :3] @ rigid[i, :3, :3].T
        out[i, :3, :3] = pin.exp3(k * pin.log3(turn)) @ rigid[i, :3, :3]
    return out


@dataclass(frozen=True)
class BentLink:
    """A flexible link drawn as a chain of short boxes along its centreline.

    Attributes:
        name: link name.
        segment_size: box size along the beam axes (length, width along y, height
            along z) in [m], (3,).
        segments: display placements of the boxes' centres, base frame, (n, 4, 4).
    """

    name: str
    segment_size: np.ndarray
    segments: np.ndarray

    def __post_init__(self) -> None:
        if np.shape(self.segment_size) != (3,) or np.shape(self.segments)[1:] != (4, 4):
            raise ValueError("BentLink: segment_size must be (3,) and segments (n, 4, 4)")


@dataclass(frozen=True)
class Overlay:
    """One configuration of the boom, ready to draw.

    Attributes:
        name: ``rigid``, ``deflected`` or ``compensated``.
        q: joint values whose rigid kinematics the overlay's URDF geometry would use
            [rad], (nv,) (for ``rigid``: the target).
        oMi: display placement of every Pinocchio joint, (njoints, 4, 4).
        links: the flexible links, bent.
        endpoint: the endpoint's display position, base frame [m], (3,).
    """

    name: str
    q: np.ndarray
    oMi: np.ndarray
    links: tuple[BentLink, ...]
    endpoint: np.ndarray


@dataclass(frozen=True)
class Scene:
    """Everything the viewer draws for one pose.

    Attributes:
        exaggeration: the display factor K.
        method: the compensation method.
        overlays: rigid, deflected and compensated, in that order.
        target: the rigid endpoint (the target), base frame [m], (3,).
        deviation: the true endpoint deviation [m].
        residual: the true residual after compensation [m].
        bounds: lower and upper corner of everything drawn [m], (2, 3).
        view_axis: unit vector from the scene towards the camera, (3,).
        load: the load case.
        theory: the statics (``linear`` or ``second-order``).
        frame: the endpoint frame's name.
        view: where the camera stands, ``side``, ``front`` or ``top``.
    """

    exaggeration: float
    method: str
    overlays: tuple[Overlay, Overlay, Overlay]
    target: np.ndarray
    deviation: float
    residual: float
    bounds: np.ndarray
    view_axis: np.ndarray
    load: Load = field(default_factory=Load)
    theory: str = DEFAULT_THEORY
    frame: str = ""
    view: str = "side"

    def overlay(self, name: str) -> Overlay:
        """The overlay called ``name``."""
        return next(o for o in self.overlays if o.name == name)


def link_section(boom: Boom, name: str) -> tuple[float, float]:
    """Width (along beam y) and height (along beam z) of a link's section in [m].

    From the link's first ``<visual>`` box or cylinder; 3 % of the span otherwise.
    """
    flex = next(f for f in boom.flex_links if f.name == name)
    return flex.section or (0.03 * flex.length, 0.03 * flex.length)


def _bent(boom: Boom, rigid: PoseState, actual: PoseState | None, k: float) -> tuple[BentLink, ...]:
    out = []
    for flex in boom.flex_links:
        step = flex.length / SEGMENTS
        x = (np.arange(SEGMENTS) + 0.5) * step
        frames_r = boom.section_frames(rigid, flex.name, x, deflected=False)
        if actual is None:
            frames = frames_r
        else:
            frames = exaggerate(frames_r, boom.section_frames(actual, flex.name, x), k)
        width, height = link_section(boom, flex.name)
        # Slightly longer boxes close the gaps that bending opens between them.
        out.append(BentLink(flex.name, np.array([1.04 * step, width, height]), frames))
    return tuple(out)


def screen_axes(view_axis: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The screen's right and up directions for a camera along ``view_axis``, (3,) each.

    Up is the world's vertical as far as the view allows, as with an orbiting camera.
    """
    right = np.cross([0.0, 0.0, 1.0], view_axis)
    right /= np.linalg.norm(right)
    return right, np.cross(view_axis, right)


def build_scene(
    boom: Boom,
    state: PoseState,
    compensation: Compensation,
    exaggeration: float = 20.0,
    view: str = "auto",
) -> Scene:
    """The three overlays and markers for one pose, exaggerated K times.

    Args:
        boom: the boom.
        state: the pose state at the target angles.
        compensation: the compensation computed for that pose.
        exaggeration: display factor K > 0 for every displacement from the rigid shape.
        view: where the camera stands: ``side`` (square to the plane the boom luffs in,
            where its sag shows) or ``front`` (in that plane, beyond the tip looking back
            at the base, where sideways deflection such as wind shows), ``top`` (from
            above, 80° up) or ``auto`` (the one in which the endpoint's deviation looks
            longest).

    Returns:
        The scene.
    """
    where = "build_scene"
    if not isinstance(boom, Boom):
        raise ArgumentError("boom", boom, "a boomkit.Boom (boomkit.load(path) makes one)", where)
    if not isinstance(state, PoseState):
        raise ArgumentError("state", state, "a PoseState (what Boom.pose returns)", where)
    if not isinstance(compensation, Compensation):
        raise ArgumentError(
            "compensation", compensation, "a Compensation (what Boom.compensate returns)", where
        )
    if not isinstance(view, str) or view not in VIEWS:
        raise BoomkitError(f"view must be one of {', '.join(VIEWS)}, got {view!r}")
    if not isinstance(exaggeration, Real) or isinstance(exaggeration, bool):
        raise ArgumentError("exaggeration", exaggeration, "a number > 0", where)
    if not (np.isfinite(exaggeration) and 0 < exaggeration <= MAX_EXAGGERATION):
        raise BoomkitError(
            f"exaggeration must be in (0, {MAX_EXAGGERATION:g}], got {exaggeration!r}"
        )
    k = float(exaggeration)
    commanded = boom.pose(
        compensation.q_command,
        load=state.load,
        frame=state.frame,
        allow_outside_limits=True,
        theory=state.theory,
    )
    target = state.endpoint_rigid
    rigid = Overlay("rigid", state.q, state.oMi_rigid, _bent(boom, state, None, k), target)
    deflected = Overlay(
        "deflected",
        state.q,
        exaggerate(state.oMi_rigid, state.oMi_deflected, k),
        _bent(boom, state, state, k),
        target + k * (state.endpoint_deflected - target),
    )
    compensated = Overlay(
        "compensated",
        compensation.q_command,
        exaggerate(state.oMi_rigid, commanded.oMi_deflected, k),
        _bent(boom, state, commanded, k),
        target + k * (compensation.endpoint_compensated - target),
    )
    overlays = (rigid, deflected, compensated)
    points = [target]
    for o in overlays:
        points.extend(o.oMi[:, :3, 3])
        points.append(o.endpoint)
        for link in o.links:
            points.extend(link.segments[:, :3, 3])
    pts = np.array(points)
    axis = np.array([0.0, -1.0, 0.0])
    if boom.flex_links:
        first = boom.flex_links[0]
        luff = state.oMi_rigid[first.joint_id][:3, :3] @ first.joint_axis
        luff[2] = 0.0
        # A first flexible link turned about a vertical axis has no side to be seen from.
        if np.linalg.norm(luff) > 1e-6:
            axis = luff
    side = axis / np.linalg.norm(axis)
    front = np.cross(side, [0.0, 0.0, 1.0])
    # Beyond the tip: on the side of the base frame's vertical that the target is.
    if float(front[:2] @ target[:2]) < 0:
        front = -front
    # From above, a little behind the base, so that the boom reaches up the screen
    # (straight down would leave an orbiting camera no up).
    top = np.array([0.0, 0.0, 1.0]) - math.tan(math.radians(90.0 - TOP_ELEVATION)) * front
    axes = {"side": side, "front": front, "top": top / np.linalg.norm(top)}
    if view == "auto":
        # The view in which the endpoint's deviation shows the longest on screen (the
        # first of side, front, top on a tie): sag shows from the side and the front,
        # sideways deflection from the front and above.
        shift = state.endpoint_deflected - target
        shown = {a: float(np.linalg.norm(shift - (shift @ v) * v)) for a, v in axes.items()}
        best = max(shown.values())
        view = next(a for a in axes if shown[a] >= best * (1 - 1e-9))
    axis = axes[view]
    return Scene(
        exaggeration=k,
        method=compensation.method,
        overlays=overlays,
        target=target.copy(),
        deviation=state.deviation,
        residual=compensation.residual,
        bounds=np.array([pts.min(0), pts.max(0)]),
        view_axis=axis,
        load=state.load,
        theory=state.theory,
        frame=state.frame,
        view=view,
    )


#: Most poses of a path drawn as keyframes (a longer path is thinned evenly, ends kept).
MAX_PATH_FRAMES = 24


def path_scenes(
    boom: Boom,
    target: np.ndarray,
    q: np.ndarray,
    rigid_q: np.ndarray,
    load: Load | None = None,
    frame: str | None = None,
    theory: str = DEFAULT_THEORY,
    exaggeration: float = 20.0,
    view: str = "auto",
) -> list[Scene]:
    """The scenes of a trajectory (``boomkit path``), at most :data:`MAX_PATH_FRAMES`.

    At each drawn sample: grey, the rigid boom at the rigid inverse kinematics' angles
    (its endpoint on the sample); red, the bent boom at those angles (what a controller
    ignoring deflection gets); green, the bent boom at the command.

    Args:
        boom: the boom.
        target: the samples [m], (k, 3).
        q: the commands [rad], (k, nv).
        rigid_q: the rigid inverse kinematics' answers [rad], (k, nv).
        load: the load case the path was computed for.
        frame: the endpoint frame.
        theory: the statics.
        exaggeration: display factor K.
        view: as :func:`build_scene`; ``auto`` decides on the first sample for all.
    """
    k = target.shape[0]
    keep = np.unique(np.round(np.linspace(0, k - 1, min(k, MAX_PATH_FRAMES))).astype(int))
    scenes: list[Scene] = []
    for i in keep:
        state = boom.pose(
            rigid_q[i], load=load, frame=frame, allow_outside_limits=True, theory=theory
        )
        commanded = boom.pose(
            q[i], load=load, frame=frame, allow_outside_limits=True, theory=theory
        )
        comp = Compensation(
            method="path",
            source="model",
            theory=state.theory,
            joint_names=boom.joint_names,
            q_target=rigid_q[i],
            q_command=q[i],
            endpoint_target=target[i],
            endpoint_compensated=commanded.endpoint_deflected,
            orientation_residual=0.0,
            iterations=0,
            limited=(),
            unmet=(),
        )
        scene = build_scene(boom, state, comp, exaggeration, scenes[0].view if scenes else view)
        scenes.append(scene)
    return scenes
