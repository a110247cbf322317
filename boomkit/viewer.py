"""meshcat viewer: rigid, deflected and compensated overlays of a boom, in the browser.

The viewer only places geometry that :mod:`boomkit.scene` computed. The rigid overlay
is the URDF's visual geometry through Pinocchio's ``MeshcatVisualizer`` (grey,
semi-transparent); the deflected (red) and compensated (green) overlays reuse the
URDF geometry of the rigid links, placed at the exaggerated joint placements, and draw
every flexible link as a chain of short boxes along its bent centreline. Markers: the
target (blue), the deflected endpoint (red) with a line from the target, the
compensated endpoint (green). A label states the exaggeration and the true numbers.

meshcat 0.3.2's own server listens on every interface and outlives its parent unless
killed; a :class:`Viewer` starts :mod:`boomkit.meshcat_server` instead (loopback only,
ending with its parent whatever kills it) and stops it in :meth:`Viewer.close` (also
on exit).
"""

from __future__ import annotations

import atexit
import contextlib
import io
import math
import subprocess
import sys
import warnings
from collections.abc import Sequence
from pathlib import Path

import meshcat
import meshcat.geometry as g
import meshcat.transformations as tf
import numpy as np
import pinocchio as pin
from meshcat.animation import Animation
from pinocchio.visualize import MeshcatVisualizer

from boomkit.boom import Boom
from boomkit.compensation import Compensation, compensate
from boomkit.errors import BoomkitError
from boomkit.scene import COLORS, Overlay, Scene, build_scene, screen_axes
from boomkit.states import PoseState

__all__ = ["Viewer", "show"]

#: Frames per pose in an animation (meshcat's default clip rate is 30 fps).
FRAMES_PER_POSE = 30
#: meshcat's camera field of view (vertical) [deg], and the window's width / height
#: that framing assumes.
FOV = 75.0
WINDOW_ASPECT = 1.6
#: The label's share of the window's width.
LABEL_SHARE = 0.6
#: The rigid boom's axis line and joints, drawn over everything.
REFERENCE_COLOR = 0x303030


def _rgba(color: int, alpha: float) -> list[float]:
    return [((color >> s) & 0xFF) / 255.0 for s in (16, 8, 0)] + [alpha]


def _label_png(lines: Sequence[str]) -> tuple[bytes, float]:
    """The label as a PNG, and its aspect ratio (width / height)."""
    from PIL import Image, ImageDraw, ImageFont

    size = 44
    try:
        font = ImageFont.load_default(size=size)
    except TypeError:  # Pillow < 10.1 has one bitmap size only
        font = ImageFont.load_default()
    pad, gap = 24, 10
    measure = ImageDraw.Draw(Image.new("RGB", (1, 1)))
    boxes = [measure.textbbox((0, 0), line, font=font) for line in lines]
    width = int(max(b[2] for b in boxes)) + 2 * pad
    height = int(sum(b[3] - b[1] for b in boxes)) + gap * (len(lines) - 1) + 2 * pad
    image = Image.new("RGB", (width, height), (255, 255, 255))
    draw = ImageDraw.Draw(image)
    y = pad
    for line, box in zip(lines, boxes, strict=True):
        draw.text((pad, y - box[1]), line, fill=(20, 20, 20), font=font)
        y += int(box[3] - box[1]) + gap
    buffer = io.BytesIO()
    image.save(buffer, format="PNG")
    return buffer.getvalue(), width / height


def label_lines(
    boom: Boom, scene: Scene, q_deg: Sequence[float] | None = None, caption: str = ""
) -> list[str]:
    """The text of a scene's label: exaggeration and true deviation and residual.

    Args:
        boom: the boom.
        scene: the scene.
        q_deg: the joint values to state, or none.
        caption: words for the first line, after the boom's name (``sample 3 of 118``).
    """
    pose = f"  {caption}" if caption else ""
    if q_deg is not None:
        pose += "  q = (" + ", ".join(f"{v:g}" for v in q_deg) + ")°"
    pose += f"  (seen from the {scene.view})"
    k = scene.exaggeration
    scale = "true scale" if k == 1 else f"displacements exaggerated {k:g} times (true scale: 1)"
    scale += f"; {scene.load.describe()}; {scene.theory} statics"
    if scene.aim is not None:
        return [
            f"{boom.urdf_path.name}{pose}",
            scale,
            f"the bent endpoint misses the target by {scene.residual * 1000:.3f} mm; "
            f"the rigid one (deflection ignored) by {scene.deviation * 1000:.1f} mm",
            "grey: rigid at the command (dark line: its axis)   red: bent at the command   "
            "blue ring and cross: target",
        ]
    if scene.method == "path":
        return [
            f"{boom.urdf_path.name}{pose}",
            scale,
            f"misses the path by {scene.residual * 1000:.3f} mm at the command, "
            f"{scene.deviation * 1000:.1f} mm at rigid IK",
            "grey: rigid IK   red: bent at rigid IK   green: bent at the command   blue: path",
        ]
    if scene.method == "none":
        # Without compensation the green boom would lie exactly on the red one.
        return [
            f"{boom.urdf_path.name}{pose}",
            scale,
            f"true deviation {scene.deviation * 1000:.1f} mm; no compensation (--method none)",
            "grey: rigid (dark line: its axis)   red: deflected   blue: target",
        ]
    return [
        f"{boom.urdf_path.name}{pose}",
        scale,
        f"true deviation {scene.deviation * 1000:.1f} mm; residual after "
        f"'{scene.method}' compensation {scene.residual * 1000:.2f} mm",
        "grey: rigid (dark line: its axis)   red: deflected   green: compensated   blue: target",
    ]


def _start_server() -> tuple[subprocess.Popen, str]:
    """Start :mod:`boomkit.meshcat_server`; its process and ZMQ address."""
    proc = subprocess.Popen(
        [sys.executable, "-u", "-m", "boomkit.meshcat_server"],
        stdin=subprocess.PIPE,  # the server ends when this pipe closes
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        start_new_session=True,  # Ctrl-C at the terminal is ours to handle, not its
    )
    assert proc.stdout is not None
    while True:
        line = proc.stdout.readline().decode("utf-8").strip()
        if line.startswith("zmq_url="):
            proc.stdout.readline()  # web_url=…
            return proc, line.split("=", 1)[1]
        if proc.poll() is not None:
            errors = proc.stderr.read().decode("utf-8", "replace") if proc.stderr else ""
            last = errors.strip().splitlines()[-1] if errors.strip() else "no message"
            raise BoomkitError(f"the meshcat server could not start ({last})")


class Viewer:
    """A meshcat scene of boomkit overlays.

    Args:
        vis: a running ``meshcat.Visualizer`` to draw into (a notebook's); when
            ``None``, a meshcat server is started on free local ports and owned by this
            viewer, which stops it in :meth:`close`.
        package_dirs: folders where ``package://`` meshes are found.
    """

    def __init__(
        self, vis: meshcat.Visualizer | None = None, package_dirs: Sequence[str] = ()
    ) -> None:
        self._proc: subprocess.Popen | None = None
        self.package_dirs = [str(d) for d in package_dirs]
        self._visual: tuple[Boom, pin.GeometryModel] | None = None
        if vis is None:
            self._proc, zmq_url = _start_server()
            atexit.register(self.close)
            with contextlib.redirect_stdout(io.StringIO()):  # meshcat prints its URL
                vis = meshcat.Visualizer(zmq_url=zmq_url)
        self.vis = vis

    @property
    def url(self) -> str:
        """The viewer's web address."""
        return self.vis.url()

    @property
    def server_pid(self) -> int | None:
        """Process id of the meshcat server this viewer owns, if any."""
        return None if self._proc is None else self._proc.pid

    def close(self) -> None:
        """Stop the meshcat server this viewer started (no-op for a borrowed one)."""
        proc, self._proc = self._proc, None
        if proc is None:
            return
        with contextlib.suppress(Exception):
            self.vis.window.zmq_socket.close(linger=0)
        if proc.poll() is None:
            proc.terminate()
            try:
                proc.wait(timeout=5)
            except subprocess.TimeoutExpired:
                proc.kill()
                proc.wait(timeout=5)
        for pipe in (proc.stdin, proc.stdout, proc.stderr):
            if pipe is not None:
                with contextlib.suppress(Exception):
                    pipe.close()

    def __enter__(self) -> Viewer:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def static_html(self) -> str:
        """The scene as one self-contained HTML page (meshcat's static export)."""
        return self.vis.static_html()

    # -- drawing ---------------------------------------------------------------------
    def show(
        self,
        boom: Boom,
        scene: Scene,
        q_deg: Sequence[float] | None = None,
        polyline: np.ndarray | None = None,
        caption: str = "",
    ) -> None:
        """Draw one pose's scene (replacing what was drawn).

        Args:
            boom: the boom.
            scene: the scene.
            q_deg: the joint values shown in the label, or none.
            polyline: points of a path drawn with it [m], (k, 3), or none.
            caption: words for the label's first line (``sample 3 of 118``).
        """
        self._clear()
        self._draw_path(polyline)
        framing = _framing([scene], polyline)
        self._draw(boom, scene, "", q_deg, framing[2], caption)
        self._frame_camera([scene], framing)

    def animate(
        self,
        boom: Boom,
        scenes: Sequence[Scene],
        q_deg: Sequence[Sequence[float]] | None = None,
        polyline: np.ndarray | None = None,
        captions: Sequence[str] | None = None,
    ) -> None:
        """Draw several poses as an animation, one keyframe per pose.

        Every moment of it shows one pose, the first and the last included: played to
        its end it holds the last pose.

        Args:
            boom: the boom.
            scenes: one per keyframe.
            q_deg: the joint values shown in each label, or none.
            polyline: points of a path drawn under every keyframe [m], (k, 3), or none.
            captions: words for each label's first line (``sample 3 of 118``), or none.
        """
        self._clear()
        self._draw_path(polyline)
        anim = Animation()
        framing = _framing(scenes, polyline)
        distance = framing[2]
        for k, scene in enumerate(scenes):
            shown = None if q_deg is None else q_deg[k]
            self._draw(boom, scene, f"poses/{k}/", shown, distance, captions[k] if captions else "")
        n = len(scenes)
        # Pose k shows from frame k·F until (k + 1)·F; the last keyframe holds the last pose.
        for k in range(n + 1):
            for j in range(n):
                with anim.at_frame(self.vis, k * FRAMES_PER_POSE) as frame:
                    frame[f"poses/{j}"].set_property("visible", "boolean", j == min(k, n - 1))
        # Visibility is the animation's alone: no pose is hidden outside it. three.js
        # writes an animated value only when it differs from the one it wrote before,
        # starting from the value the node had when the animation was loaded, which in
        # meshcat's static export (and for a browser that connects later) comes before
        # any property of the scene: a pose hidden outside the animation stayed hidden
        # when the first frame played was already the end (a slow page), and the scene
        # came out empty.
        self.vis.set_animation(anim, play=True, repetitions=1)
        self._frame_camera(scenes, framing)

    def _draw_path(self, polyline: np.ndarray | None) -> None:
        if polyline is None or len(polyline) < 2:
            return
        points = np.asarray(polyline, dtype=np.float32).T
        self.vis["path"].set_object(
            g.Line(
                g.PointsGeometry(points),
                g.LineBasicMaterial(color=COLORS["target"], linewidth=3),
            )
        )

    def _clear(self) -> None:
        for name in ("rigid", "deflected", "compensated", "markers", "label", "poses", "path"):
            self.vis[name].delete()

    def _draw(
        self,
        boom: Boom,
        scene: Scene,
        prefix: str,
        q_deg: Sequence[float] | None,
        distance: float,
        caption: str = "",
    ) -> None:
        model = boom.model
        flexible = {f.name for f in boom.flex_links}
        visual = self._visual_model(boom)
        for overlay in scene.overlays:
            if overlay.name == "compensated" and scene.method == "none":
                continue  # it would hide the red boom exactly
            rigid_oMi = scene.overlay("rigid").oMi
            self._draw_overlay(boom, model, visual, flexible, overlay, rigid_oMi, prefix)
        self._draw_rigid_reference(boom, scene, prefix)
        self._draw_markers(scene, prefix)
        self._draw_label(boom, scene, prefix, q_deg, distance, caption)

    def _draw_rigid_reference(self, boom: Boom, scene: Scene, prefix: str) -> None:
        # The grey rigid boom nearly coincides with the green compensated one and hides
        # under it; its axis line and joints are drawn over everything, so all three read.
        model = boom.model
        oMi = scene.overlay("rigid").oMi
        pairs = [(oMi[model.parents[i]], oMi[i]) for i in range(2, model.njoints)]
        if scene.frame:
            tip = oMi[model.frames[boom.boom_model.frame_id(scene.frame)].parentJoint]
            pairs.append((tip, tf.translation_matrix(scene.target)))
        if not pairs:
            return
        ends = np.array([[a[:3, 3], b[:3, 3]] for a, b in pairs]).reshape(-1, 3)
        on_top = {"depthTest": False, "transparent": True, "opacity": 0.9}
        self.vis[f"{prefix}rigid/reference/axis"].set_object(
            g.LineSegments(
                g.PointsGeometry(ends.T.astype(np.float32)),
                g.LineBasicMaterial(color=REFERENCE_COLOR, linewidth=2, **on_top),
            )
        )
        span = float(np.linalg.norm(scene.bounds[1] - scene.bounds[0]))
        joint = g.Sphere(max(0.005 * span, 1e-3))
        material = g.MeshBasicMaterial(color=REFERENCE_COLOR, **on_top)
        for i in range(1, model.njoints):
            node = self.vis[f"{prefix}rigid/reference/joints/{i}"]
            node.set_object(joint, material)
            node.set_transform(tf.translation_matrix(oMi[i][:3, 3]))

    def _visual_model(self, boom: Boom) -> pin.GeometryModel:
        """The URDF's visual geometry, or sticks between the joints when meshes are missing."""
        if self._visual is not None and self._visual[0] is boom:
            return self._visual[1]
        model = boom.model
        try:
            visual = pin.buildGeomFromUrdf(
                model, str(boom.urdf_path), pin.GeometryType.VISUAL, package_dirs=self.package_dirs
            )
        except Exception as exc:  # a mesh that cannot be found, for instance
            warnings.warn(
                f"{boom.urdf_path.name}: visual geometry not loaded ({exc}); drawing simple "
                "shapes instead (give the mesh folders with --package-dir)",
                stacklevel=3,
            )
            visual = stick_model(model)
        self._confine_meshes(boom, visual)
        self._visual = (boom, visual)
        return visual

    def _confine_meshes(self, boom: Boom, visual: pin.GeometryModel) -> None:
        """Leave out meshes outside the URDF's folder and the package folders.

        A URDF can name any file as a mesh (``/home/…/secret.obj``), and a static HTML
        export embeds what it reads: only files under the URDF's own folder and the
        ``--package-dir`` folders are drawn.
        """
        roots = [
            Path(boom.urdf_path).resolve().parent,
            *(Path(d).resolve() for d in self.package_dirs),
        ]
        outside = []
        for geom in list(visual.geometryObjects):
            mesh = getattr(geom, "meshPath", "")
            if not mesh or not Path(mesh).is_file():
                continue  # a primitive shape ("BOX", "CYLINDER"): nothing read from disk
            resolved = Path(mesh).resolve()
            if not any(resolved.is_relative_to(root) for root in roots):
                outside.append((geom.name, mesh))
        for name, _ in outside:
            visual.removeGeometryObject(name)
        if outside:
            warnings.warn(
                f"{boom.urdf_path.name}: mesh {outside[0][1]}"
                + (f" and {len(outside) - 1} more" if len(outside) > 1 else "")
                + " lie(s) outside the URDF's folder and the --package-dir folders; not read",
                stacklevel=4,
            )

    def _draw_overlay(
        self,
        boom: Boom,
        model: pin.Model,
        visual: pin.GeometryModel,
        flexible: set[str],
        overlay: Overlay,
        rigid_oMi: np.ndarray,
        prefix: str,
    ) -> None:
        color = COLORS[overlay.name]
        alpha = 0.4 if overlay.name == "rigid" else 1.0
        root = prefix + overlay.name
        viz = MeshcatVisualizer(model, visual_model=visual, collision_model=pin.GeometryModel())
        viz.initViewer(viewer=self.vis)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", UserWarning)
            viz.loadViewerModel(rootNodeName=root, visual_color=_rgba(color, alpha))
        for i in range(model.njoints):
            viz.data.oMi[i] = pin.SE3(overlay.oMi[i])
        viz.updatePlacements(pin.GeometryType.VISUAL)
        if overlay.name == "rigid":
            return
        for geom in visual.geometryObjects:
            # The straight boxes of the flexible links give way to the bent chains, and
            # parts that do not move from the rigid overlay are drawn there only.
            still = np.allclose(overlay.oMi[geom.parentJoint], rigid_oMi[geom.parentJoint])
            if model.frames[geom.parentFrame].name in flexible or still:
                node = viz.getViewerNodeName(geom, pin.GeometryType.VISUAL)
                self.vis[node].set_property("visible", False)
        material = g.MeshLambertMaterial(color=color)
        for link in overlay.links:
            box = g.Box(link.segment_size.tolist())
            for k, placement in enumerate(link.segments):
                node = self.vis[f"{root}/bent/{link.name}/{k}"]
                node.set_object(box, material)
                node.set_transform(placement)

    def _draw_markers(self, scene: Scene, prefix: str) -> None:
        span = float(np.linalg.norm(scene.bounds[1] - scene.bounds[0]))
        radius = max(0.012 * span, 1e-3)
        # The blue ring: the target, which is the rigid endpoint unless the scene has an
        # aim of its own (a reach's target; the rigid endpoint is then the grey boom's).
        aim = scene.target if scene.aim is None else scene.aim
        markers = {
            "target": (aim, COLORS["target"], radius),
            "deflected": (scene.overlay("deflected").endpoint, COLORS["deflected"], radius),
        }
        if scene.method != "none":
            markers["compensated"] = (
                scene.overlay("compensated").endpoint,
                COLORS["compensated"],
                radius,
            )
        for name, (point, color, r) in markers.items():
            node = self.vis[f"{prefix}markers/{name}"]
            if name == "target":
                # An open ring facing the camera, so that a compensated endpoint on
                # target stays visible inside it.
                right, up = screen_axes(scene.view_axis)
                t = np.linspace(0.0, 2 * np.pi, 48, endpoint=False)
                ring = 2.2 * r * (np.outer(np.cos(t), right) + np.outer(np.sin(t), up))
                node.set_object(
                    g.LineLoop(
                        g.PointsGeometry(ring.T.astype(np.float32)),
                        g.LineBasicMaterial(color=color, linewidth=3),
                    )
                )
                if scene.aim is not None:
                    # A reach's target: cross hairs too, over everything, so that it
                    # reads on the blue sky and behind the red endpoint it should meet.
                    arms = np.array([-3.3, -1.1, 1.1, 3.3]) * r
                    hairs = np.vstack([np.outer(arms, right), np.outer(arms, up)])
                    self.vis[f"{prefix}markers/target/hairs"].set_object(
                        g.LineSegments(
                            g.PointsGeometry(hairs.T.astype(np.float32)),
                            g.LineBasicMaterial(
                                color=color, linewidth=3, depthTest=False, transparent=True
                            ),
                        )
                    )
            else:
                node.set_object(g.Sphere(r), g.MeshLambertMaterial(color=color))
            node.set_transform(tf.translation_matrix(point))
        line = np.array([aim, scene.overlay("deflected").endpoint]).T.astype(np.float32)
        self.vis[f"{prefix}markers/deviation_line"].set_object(
            g.Line(g.PointsGeometry(line), g.LineBasicMaterial(color=0x202020, linewidth=2))
        )

    def _draw_label(
        self,
        boom: Boom,
        scene: Scene,
        prefix: str,
        q_deg: Sequence[float] | None,
        distance: float,
        caption: str = "",
    ) -> None:
        png, aspect = _label_png(label_lines(boom, scene, q_deg, caption))
        low, high = scene.bounds
        right, up = screen_axes(scene.view_axis)
        # A fixed share of the window's width, whatever the boom's size, so that the
        # text is as legible on a 60 m boom as on a 20 m one.
        width = LABEL_SHARE * WINDOW_ASPECT * 2 * distance * math.tan(math.radians(FOV / 2))
        height = width / aspect
        # Just above what is drawn, on screen.
        centre = (low + high) / 2
        reach_up = float(np.max(_corners(low, high) @ up) - centre @ up)
        centre = centre + (reach_up + 0.15 * height + height / 2) * up
        pose = np.eye(4)
        pose[:3, :3] = np.column_stack([right, up, scene.view_axis])
        pose[:3, 3] = centre
        texture = g.ImageTexture(image=g.PngImage(png))
        material = g.MeshBasicMaterial(map=texture)
        node = self.vis[f"{prefix}label"]
        node.set_object(g.Box([width, height, 1e-3 * width]), material)
        node.set_transform(pose)

    def _frame_camera(
        self, scenes: Sequence[Scene], framing: tuple[np.ndarray, float, float]
    ) -> None:
        centre, extent, distance = framing
        axis = scenes[0].view_axis
        # meshcat's orbit controls always look at the world origin: move the drawing so
        # that its centre is there. Positions under /meshcat stay the core's own.
        self.vis["/meshcat"].set_transform(tf.translation_matrix(-centre))
        # Seen from a little above, so that the ground grid reads as a floor.
        elevation = math.radians(12.0)
        offset = distance * (
            math.cos(elevation) * axis + math.sin(elevation) * np.array([0, 0, 1.0])
        )
        self.vis["/Cameras/default"].set_transform(np.eye(4))
        self.vis["/Cameras/default/rotated/<object>"].set_property(
            "position", [float(offset[0]), float(offset[2]), float(-offset[1])]
        )
        low = np.min([s.bounds[0] for s in scenes], axis=0)
        ground = float(low[2] - centre[2]) - 0.02 * extent
        grid = tf.translation_matrix([0.0, 0.0, ground])
        self.vis["/Grid"].set_transform(grid @ tf.scale_matrix(max(2.0, extent / 15.0)))
        # meshcat's own axes triad at the origin sits next to the label and means nothing.
        self.vis["/Axes"].set_property("visible", False)


def _corners(low: np.ndarray, high: np.ndarray) -> np.ndarray:
    """The eight corners of the box from ``low`` to ``high`` [m], (8, 3)."""
    return np.array(
        [[x, y, z] for x in (low[0], high[0]) for y in (low[1], high[1]) for z in (low[2], high[2])]
    )


def _framing(
    scenes: Sequence[Scene], polyline: np.ndarray | None = None
) -> tuple[np.ndarray, float, float]:
    """Where the camera looks and how far it stands back to fit every scene and its label.

    Args:
        scenes: what is drawn.
        polyline: a path drawn with them [m], (k, 3), or none.

    Returns:
        The point looked at [m] (3,), the diagonal of what is drawn [m], and the
        camera's distance from that point [m].
    """
    lows = [s.bounds[0] for s in scenes]
    highs = [s.bounds[1] for s in scenes]
    if polyline is not None and len(polyline):
        lows.append(np.min(polyline, axis=0))
        highs.append(np.max(polyline, axis=0))
    low = np.min(lows, axis=0)
    high = np.max(highs, axis=0)
    axis = scenes[0].view_axis
    right, up = screen_axes(axis)
    corners = _corners(low, high)
    # Room for the label above the drawing, on screen.
    label_room = 0.35 * float(np.linalg.norm(high - low))
    centre = (low + high) / 2 + 0.5 * label_room * up
    extent = float(np.linalg.norm(high - low + label_room * up))
    across = float(np.ptp(corners @ right))
    tall = float(np.ptp(corners @ up)) + label_room
    # meshcat's camera (fov 75°) hangs under a node that turns y-up into z-up.
    # Fit the taller of height and width.
    distance = 0.75 * max(tall, across / WINDOW_ASPECT) / math.tan(math.radians(FOV / 2))
    distance += 0.5 * float(np.ptp(corners @ axis))
    return centre, extent, distance


def stick_model(model: pin.Model) -> pin.GeometryModel:
    """Simple shapes for a robot without loadable meshes: a thin cylinder per joint offset."""
    import coal

    sticks = pin.GeometryModel()
    lengths = [
        np.linalg.norm(model.jointPlacements[c].translation) for c in range(1, model.njoints)
    ]
    radius = max(0.01 * max(lengths, default=1.0), 1e-3)
    for c in range(1, model.njoints):
        offset = np.array(model.jointPlacements[c].translation)
        length = float(np.linalg.norm(offset))
        if length < 1e-9:
            continue
        # coal's cylinder runs along its z axis: turn z onto the offset, centred halfway.
        z = offset / length
        x = np.cross([0.0, 1.0, 0.0] if abs(z[1]) < 0.9 else [1.0, 0.0, 0.0], z)
        x /= np.linalg.norm(x)
        placement = pin.SE3(np.column_stack([x, np.cross(z, x), z]), offset / 2)
        parent = model.parents[c]
        frame = model.getFrameId(model.names[parent]) if parent else 0
        stick = pin.GeometryObject(
            f"stick_{model.names[c]}", parent, frame, placement, coal.Cylinder(radius, length)
        )
        stick.meshColor = np.array([0.6, 0.6, 0.6, 1.0])
        sticks.addGeometryObject(stick)
    return sticks


def show(
    boom: Boom,
    state: PoseState,
    compensation: Compensation | None = None,
    exaggeration: float = 20.0,
    vis: meshcat.Visualizer | None = None,
    view: str = "auto",
) -> Viewer:
    """Draw one pose in a meshcat viewer, e.g. from a notebook.

    Args:
        boom: the boom.
        state: its pose state (from :meth:`boomkit.Boom.pose`).
        compensation: the compensation to draw; ``exact`` is computed when ``None``.
        exaggeration: display factor for every displacement from the rigid shape.
        vis: a running ``meshcat.Visualizer``; a new server is started when ``None``
            (call :meth:`Viewer.close` to stop it).
        view: ``auto``, ``side`` or ``front`` (see :func:`boomkit.scene.build_scene`).

    Returns:
        The viewer.
    """
    if compensation is None:
        compensation = compensate(
            boom, state.q, "exact", state.load, state.frame, allow_outside_limits=True
        )
    viewer = Viewer(vis)
    viewer.show(boom, build_scene(boom, state, compensation, exaggeration, view))
    return viewer
