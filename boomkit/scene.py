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
from boomkit.compensation import Compensation, compensate
from boomkit.errors import ArgumentError, BoomkitError
from boomkit.model import Load
from boomkit.states import DEFAULT_THEORY, PoseState

__all__ = [
    "COLORS",
    "BentLink",
    "Overlay",
    "Scene",
    "build_scene",
    "command_scene",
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
#: Least share of the boom's length that ``auto`` leaves on screen: a view in which the
#: boom is seen more nearly end on than this (a line, or a dot) is not chosen.
MIN_SPAN_SHOWN = 0.5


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
        aim: a point the endpoint is meant to reach (``boomkit reach``'s target), at
            its display position (exaggerated as the boom is), base frame [m], (3,);
            ``None`` when the scene has none. The scene is then the bent boom at a
            command: ``residual`` is the true distance of its endpoint from the aim.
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
    aim: np.ndarray | None = None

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


def span_shown(joints: np.ndarray, view_axis: np.ndarray) -> float:
    """The share of a boom's length that a camera along ``view_axis`` sees, in [0, 1].

    Args:
        joints: the points of the boom's axis, base to endpoint [m], (n, 3).
        view_axis: unit vector towards the camera, (3,).

    Returns:
        Σ |dᵢ projected on the screen| / Σ |dᵢ| over the axis's pieces dᵢ (1 when the
        boom has no length).
    """
    pieces = np.diff(np.asarray(joints, dtype=float), axis=0)
    length = float(np.linalg.norm(pieces, axis=1).sum())
    if length <= 0.0:
        return 1.0
    seen = pieces - np.outer(pieces @ view_axis, view_axis)
    return float(np.linalg.norm(seen, axis=1).sum()) / length


def build_scene(
    boom: Boom,
    state: PoseState,
    compensation: Compensation,
    exaggeration: float = 20.0,
    view: str = "auto",
    aim: object = None,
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
            above, 80° up) or ``auto``: of the views that show at least
            :data:`MIN_SPAN_SHOWN` of the boom's length (see :func:`span_shown`), the one
            in which the endpoint's deviation looks longest.
        aim: a point the endpoint is meant to reach [m], (3,) (``boomkit reach``'s
            target), drawn as the target; ``state`` is then the pose at the command and
            ``compensation`` its ``none`` compensation. ``None``: no such point.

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
    goal = None
    if aim is not None:
        goal = np.asarray(aim, dtype=float)
        if goal.shape != (3,) or not np.all(np.isfinite(goal)):
            raise ArgumentError("aim", aim, "three finite coordinates [m]", where)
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
    shown_aim = None if goal is None else target + k * (goal - target)
    points = [target] if shown_aim is None else [target, shown_aim]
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
        # sideways deflection from the front and above. But not one that sees the boom
        # end on (a boom stretched out horizontally is a line from the front): of those
        # the one that shows the most of it.
        axis_points = np.vstack([state.oMi_rigid[1:, :3, 3], target])
        span = {a: span_shown(axis_points, v) for a, v in axes.items()}
        shift = state.endpoint_deflected - target
        shown = {a: float(np.linalg.norm(shift - (shift @ v) * v)) for a, v in axes.items()}
        fair = [a for a in axes if span[a] >= MIN_SPAN_SHOWN] or [max(span, key=span.__getitem__)]
        best = max(shown[a] for a in fair)
        view = next(a for a in fair if shown[a] >= best * (1 - 1e-9))
    axis = axes[view]
    return Scene(
        exaggeration=k,
        method=compensation.method,
        overlays=overlays,
        target=target.copy(),
        deviation=state.deviation,
        residual=(
            compensation.residual
            if goal is None
            else float(np.linalg.norm(state.endpoint_deflected - goal))
        ),
        bounds=np.array([pts.min(0), pts.max(0)]),
        view_axis=axis,
        load=state.load,
        theory=state.theory,
        frame=state.frame,
        view=view,
        aim=shown_aim,
    )


#: Most poses of a path drawn as keyframes (a longer path is thinned evenly, ends kept).
MAX_PATH_FRAMES = 24


def path_samples(count: int) -> np.ndarray:
    """The samples of a path of ``count`` that its animation draws, (m,) ints.

    All of them, or :data:`MAX_PATH_FRAMES` evenly spread with both ends kept.
    """
    return np.unique(np.round(np.linspace(0, count - 1, min(count, MAX_PATH_FRAMES))).astype(int))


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
    samples: object = None,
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
        view: as :func:`build_scene`; ``auto`` decides on the first drawn sample for all.
        samples: the indices of the samples to draw (0-based); :func:`path_samples`
            when ``None``.
    """
    keep = path_samples(target.shape[0]) if samples is None else np.asarray(samples, dtype=int)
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


def command_scene(
    boom: Boom,
    q_command: object,
    aim: object,
    load: Load | None = None,
    frame: str | None = None,
    theory: str = DEFAULT_THEORY,
    exaggeration: float = 20.0,
    view: str = "auto",
    allow_large_deflection: bool = False,
) -> Scene:
    """The bent boom at a command, and the point it is meant to reach (a reach's result).

    Grey, the rigid boom at the command; red, the bent boom at the command; the target
    ``aim`` drawn as a blue ring at its display position, exaggerated as the boom is
    (a command that meets the target puts the red endpoint inside the ring, at any K).
    ``boomkit view --q … --target X Y Z`` and ``boomkit reach … --view`` draw this.

    Args:
        boom: the boom.
        q_command: the joint command [rad] ([m] for prismatic joints), (nv,), unchecked
            against the ranges (the caller checks).
        aim: the target, base frame [m], (3,).
        load: the load case.
        frame: the endpoint frame.
        theory: the statics.
        exaggeration: display factor K.
        view: as :func:`build_scene`.
        allow_large_deflection: draw a boom that bends beyond a quarter of its length.
    """
    state = boom.pose(
        q_command,
        load=load,
        frame=frame,
        allow_outside_limits=True,
        theory=theory,
        allow_large_deflection=allow_large_deflection,
    )
    comp = compensate(
        boom,
        state.q,
        "none",
        load,
        frame,
        allow_outside_limits=True,
        theory=theory,
        allow_large_deflection=allow_large_deflection,
    )
    return build_scene(boom, state, comp, exaggeration, view, aim=aim)
