"""``boomkit view``: the rigid, deflected and compensated boom in a browser (meshcat)."""

from __future__ import annotations

import argparse
import math
import sys
from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any, NamedTuple, TextIO

import numpy as np

from boomkit.boom import load
from boomkit.cli.common import (
    B,
    add_boom_arguments,
    add_command,
    add_frame_argument,
    add_limits_argument,
    add_theory_argument,
    angular,
    joint_values,
    number,
    pose_and_command,
    progress,
    ticking,
)
from boomkit.cli.loads import add_load_arguments, load_case
from boomkit.compensation import METHODS
from boomkit.errors import BoomkitError
from boomkit.extras import need
from boomkit.files import check_writable, refuse_overwriting_input, write_atomically

if TYPE_CHECKING:
    from tqdm import tqdm

NAME = "view"
EXAMPLES = (
    "examples:\n"
    f"  boomkit view {B} --q 0 5 -5 35\n"
    f"  boomkit view {B} --q 0 5 -5 35 --q 0 53 -73 -49 --html poses.html\n"
    f"  boomkit view {B} --q 0 5 -5 35 --method none --exaggerate 1\n"
    f"  boomkit view {B} --path trajectory.csv --html path.html\n"
    f"  boomkit view {B} --path trajectory.csv --keyframe -1 --png end.png\n"
    f"  boomkit view {B} --q 0 66.1479 -52.0905 -68.368 --target 15 0 8"
)


def add_parser(subparsers: Any) -> None:
    """Add ``view`` to the ``boomkit`` subcommands."""
    parser = add_command(subparsers, NAME, EXAMPLES, cmd_view)
    add_boom_arguments(parser)
    shown = parser.add_mutually_exclusive_group(required=True)
    shown.add_argument(
        "--q",
        nargs="+",
        type=number,
        action="append",
        metavar="Q",
        help="one value per joint, in degrees (metres for prismatic joints); repeat --q for an "
        "animation, one keyframe per pose",
    )
    shown.add_argument(
        "--path",
        dest="trajectory",
        metavar="TRAJ.csv",
        help="animate a trajectory written by `boomkit path` (give the same load options), "
        "its target polyline drawn",
    )
    parser.add_argument(
        "--target", nargs=3, type=number, metavar=("X", "Y", "Z"),
        help="draw this point [m] as the target (a blue ring and cross) and --q as the "
        "command that should reach it: the bent boom at --q, no compensation (what "
        "`boomkit reach` answers; `reach --view` draws the same)",
    )  # fmt: skip
    parser.add_argument(
        "--keyframe", dest="keyframe", type=int, metavar="K",
        help="draw only pose K of the --q poses, or sample K of the --path (0-based, as the "
        "trajectory's `sample` column; negative counts from the end: -1 is the last). "
        "Without it the HTML and the browser animate every pose, and --png draws the "
        "first pose (of a path: its first sample, on the whole polyline)",
    )  # fmt: skip
    parser.add_argument("--rad", action="store_true", help="angles of --q are in radians")
    add_frame_argument(parser)
    add_load_arguments(parser)
    add_limits_argument(parser, "draw poses outside joint ranges")
    parser.add_argument(
        "--method", choices=METHODS,
        help="compensation drawn (default: exact; with --target none, the only one)",
    )  # fmt: skip
    parser.add_argument(
        "--exaggerate",
        type=number,
        default=20.0,
        metavar="K",
        help="display factor for every displacement from the rigid shape "
        "(default: 20; 1 = true scale)",
    )
    parser.add_argument(
        "--view",
        dest="camera",
        choices=("auto", "side", "front", "top"),
        default="auto",
        help="camera square to the boom's plane (side: sag shows), in it beyond the tip "
        "(front) or above (top): sideways deflection such as wind shows from the front and "
        "above; auto (default) picks, of the views that show at least half the boom's length, "
        "the one in which the endpoint's deviation looks longest",
    )
    parser.add_argument("--html", metavar="FILE", help="write a self-contained HTML file and exit")
    parser.add_argument(
        "--png",
        metavar="FILE",
        help="render the scene in headless Chromium and write the picture (PNG), then exit; "
        "of several poses or a path, one of them (see --keyframe)",
    )
    parser.add_argument(
        "--package-dir",
        action="append",
        default=[],
        metavar="DIR",
        help="folder where package:// meshes are found (repeatable)",
    )
    parser.add_argument("--no-browser", action="store_true", help="do not open a web browser")
    add_theory_argument(parser)


def pick(count: int, given: int | None, what: str) -> int | None:
    """The 0-based index ``--keyframe`` names among ``count`` poses or samples, or ``None``.

    Raises:
        BoomkitError: ``given`` is outside ``-count … count − 1``.
    """
    if given is None:
        return None
    if not -count <= given < count:
        raise BoomkitError(
            f"--keyframe {given}: the view has {count} {what}(s): give 0 to {count - 1}, "
            f"or -{count} to -1 counting from the end"
        )
    return given % count


def cmd_view(args: argparse.Namespace) -> int:
    """``boomkit view``: draw the overlays in meshcat; serve them, or write an HTML file."""
    # A file made (--html, --png) shows its steps on a terminal: every pose (a path's
    # poses as one), then the picture; serving shows its address instead.
    poses = 1 if args.trajectory is not None or args.keyframe is not None else len(args.q)
    steps = poses + (args.png is not None)
    made = args.html is not None or args.png is not None
    with progress(steps, "view", None if made else False, unit="step", leave=False) as bar:
        return _view(args, bar)


def _view(args: argparse.Namespace, bar: tqdm) -> int:
    """:func:`cmd_view`, its progress shown on ``bar``."""
    for option in ("html", "png"):
        refuse_overwriting_input(
            getattr(args, option), args.urdf, args.beams, args.trajectory, option=f"--{option}"
        )
    if args.target is not None:
        if args.trajectory is not None:
            raise BoomkitError(
                "--target goes with --q (the command that should reach it); a --path "
                "draws its own samples as the targets"
            )
        if args.method not in (None, "none"):
            raise BoomkitError(
                f"--target draws the bent boom at --q as given: --method {args.method} does "
                "not apply (leave it out)"
            )
    args.method = args.method or ("none" if args.target is not None else "exact")
    # SIGTERM ends the command as Ctrl-C does (boomkit.cli.common.run): the meshcat
    # server is stopped, Chromium closed and the picture's scratch folder removed.
    need("meshcat")
    from boomkit.scene import MAX_EXAGGERATION, build_scene, command_scene

    boom = load(args.urdf, args.beams)
    case = load_case(args)
    if not (math.isfinite(args.exaggerate) and 0 < args.exaggerate <= MAX_EXAGGERATION):
        raise BoomkitError(
            f"--exaggerate must be a number in (0, {MAX_EXAGGERATION:g}] (1 is true scale), "
            f"got {args.exaggerate}"
        )
    for option in ("html", "png"):
        given = getattr(args, option)
        if given is not None:
            check_writable(given, f"--{option}")
    polyline = None
    captions = None
    if args.trajectory is not None:
        from boomkit.scene import path_samples, path_scenes
        from boomkit.targets import read_trajectory

        polyline, q_path, rigid_path = read_trajectory(
            args.trajectory, boom.joint_names, angular(boom), case, args.theory
        )
        for row in (*q_path, *rigid_path):
            boom.check_q(row, args.allow_outside_limits)
        count = len(polyline)
        chosen = pick(count, args.keyframe, "sample")
        # The animation's samples (the first always among them: the picture's default).
        samples = path_samples(count) if chosen is None else np.array([chosen])
        scenes = path_scenes(
            boom, polyline, q_path, rigid_path, case, args.frame, args.theory,
            args.exaggerate, args.camera, samples=samples,
        )  # fmt: skip
        bar.update()
        captions = [f"sample {i} (of 0 to {count - 1})" for i in samples]
        shown = None
        pictured = Still(scenes[0], None, captions[0])
    else:
        chosen = pick(len(args.q), args.keyframe, "pose")
        given = args.q if chosen is None else [args.q[chosen]]
        poses = [joint_values(boom, args, q) for q in given]
        scenes = []
        for q in poses:
            if args.target is not None:
                boom.check_q(q, args.allow_outside_limits)
                scene = command_scene(
                    boom, q, args.target, case, args.frame, args.theory, args.exaggerate,
                    args.camera, allow_large_deflection=args.allow_large_deflection,
                )  # fmt: skip
            else:
                state, comp = pose_and_command(boom, args, q, case)
                scene = build_scene(boom, state, comp, args.exaggerate, args.camera)
            scenes.append(scene)
            bar.update()
        shown = [list(q) for q in given] if not args.rad else None
        pictured = Still(scenes[0], None if shown is None else shown[0], "")
    return publish(
        boom, scenes, shown, polyline, captions, pictured,
        html=args.html, png=args.png, package_dirs=args.package_dir,
        open_browser=not args.no_browser, bar=bar,
    )  # fmt: skip


class Still(NamedTuple):
    """The one scene a picture (``--png``) draws, with its label's joint values and caption."""

    scene: Any
    q_deg: list[float] | None
    caption: str


def publish(
    boom: Any,
    scenes: Sequence[Any],
    shown: Sequence[Sequence[float]] | None,
    polyline: np.ndarray | None,
    captions: Sequence[str] | None,
    pictured: Still,
    *,
    html: str | None = None,
    png: str | None = None,
    package_dirs: Sequence[str] = (),
    open_browser: bool = True,
    out: TextIO | None = None,
    bar: tqdm | None = None,
) -> int:
    """Draw scenes: write them as HTML and a picture, or serve them until Ctrl-C.

    Several scenes animate, one keyframe each (``pictured`` alone goes into the picture,
    which cannot move); one scene, or a path's, is drawn still. What ``view`` and
    ``reach --view`` share.

    Args:
        boom: the boom.
        scenes: what the HTML page and the browser show.
        shown: the joint values [deg] of each scene's label, or none.
        polyline: a path's samples [m], (k, 3), drawn with every scene, or none.
        captions: words for each scene's label, or none.
        pictured: what the picture shows.
        html: the HTML file to write, or none.
        png: the picture to write, or none.
        package_dirs: folders where ``package://`` meshes are found.
        open_browser: open a web browser on the served scene.
        out: where the lines about what was written or served go (stdout when none).
        bar: a progress bar (:func:`boomkit.cli.common.progress`) the picture's
            rendering counts on, cleared before each line said.

    Returns:
        The exit status.
    """
    import signal
    import webbrowser

    need("meshcat")
    from boomkit.viewer import Viewer

    stream = sys.stdout if out is None else out
    with Viewer(package_dirs=package_dirs) as viewer:

        def draw_all() -> None:
            if len(scenes) == 1:
                first = None if shown is None else shown[0]
                viewer.show(boom, scenes[0], first, polyline, captions[0] if captions else "")
            else:
                viewer.animate(boom, scenes, shown, polyline, captions)

        if html is not None or png is not None:
            if html is not None:
                draw_all()
                write_atomically(Path(html), viewer.static_html(), "the HTML page")
                if bar is not None:
                    bar.write(f"wrote {html}", file=stream)  # the bar cleared first
                else:
                    print(f"wrote {html}", file=stream)
            if png is not None:
                from boomkit.snapshot import render_png

                # One scene, never an animation: a picture is taken at one moment, and
                # an animation's moment is the page's loading time's (and it is heavy).
                viewer.show(boom, pictured.scene, pictured.q_deg, polyline, pictured.caption)
                page = viewer.static_html()
                if bar is not None:
                    bar.set_description("view: rendering in Chromium")
                    with ticking(bar):  # its time counts on while Chromium renders
                        picture = render_png(page)
                    bar.update()
                    bar.close()
                else:
                    picture = render_png(page)
                write_atomically(png, picture, "the picture")
                print(f"wrote {png}", file=stream)
            return 0
        draw_all()
        # Ctrl-C even when started in the background (where SIGINT is inherited as
        # ignored), and SIGTERM alike, end the wait so the server is stopped too. Both
        # are in place before the line that says to press Ctrl-C, so the line holds.
        signal.signal(signal.SIGINT, signal.default_int_handler)
        signal.signal(signal.SIGTERM, lambda *_: sys.exit(0))
        try:
            print(f"{viewer.url}", file=stream)
            print(
                f"meshcat server pid {viewer.server_pid}; press Ctrl-C to stop",
                file=stream,
                flush=True,
            )
            if open_browser:
                webbrowser.open(viewer.url, new=2)
            while True:
                signal.pause()
        except KeyboardInterrupt:
            print("stopped", file=stream, flush=True)
    return 0
