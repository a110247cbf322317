"""``boomkit view``: the rigid, deflected and compensated boom in a browser (meshcat)."""

from __future__ import annotations

import argparse
import math
import sys
from typing import TYPE_CHECKING, Any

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
    f"  boomkit view {B} --path trajectory.csv --html path.html"
)


def add_parser(subparsers: Any) -> None:
    """Add ``view`` to the ``boomkit`` subcommands."""
    parser = add_command(
        subparsers,
        NAME,
        "rigid, deflected and compensated boom in a browser (meshcat)",
        EXAMPLES,
        cmd_view,
    )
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
    parser.add_argument("--rad", action="store_true", help="angles of --q are in radians")
    add_frame_argument(parser)
    add_load_arguments(parser)
    add_limits_argument(parser, "draw poses outside joint ranges")
    parser.add_argument("--method", choices=METHODS, default="exact", help="compensation drawn")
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
        "above; auto (default) picks the one in which the endpoint's deviation looks longest",
    )
    parser.add_argument("--html", metavar="FILE", help="write a self-contained HTML file and exit")
    parser.add_argument(
        "--png",
        metavar="FILE",
        help="render the scene in headless Chromium and write the picture (PNG), then exit",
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


def cmd_view(args: argparse.Namespace) -> int:
    """``boomkit view``: draw the overlays in meshcat; serve them, or write an HTML file."""
    # A file made (--html, --png) shows its steps on a terminal: every pose (a path's
    # poses as one), then the picture; serving shows its address instead.
    steps = (1 if args.trajectory is not None else len(args.q)) + (args.png is not None)
    made = args.html is not None or args.png is not None
    with progress(steps, "view", None if made else False, unit="step", leave=False) as bar:
        return _view(args, bar)


def _view(args: argparse.Namespace, bar: tqdm) -> int:
    """:func:`cmd_view`, its progress shown on ``bar``."""
    import signal
    import webbrowser
    from pathlib import Path

    for option in ("html", "png"):
        refuse_overwriting_input(
            getattr(args, option), args.urdf, args.beams, args.trajectory, option=f"--{option}"
        )
    # SIGTERM ends the command as Ctrl-C does (boomkit.cli.common.run): the meshcat
    # server is stopped, Chromium closed and the picture's scratch folder removed.
    need("meshcat")
    from boomkit.scene import build_scene
    from boomkit.viewer import Viewer

    boom = load(args.urdf, args.beams)
    case = load_case(args)
    from boomkit.scene import MAX_EXAGGERATION

    if not (math.isfinite(args.exaggerate) and 0 < args.exaggerate <= MAX_EXAGGERATION):
        raise BoomkitError(
            f"--exaggerate must be a number in (0, {MAX_EXAGGERATION:g}] (1 is true scale), "
            f"got {args.exaggerate}"
        )
    html = None
    for option in ("html", "png"):
        given = getattr(args, option)
        if given is not None:
            check_writable(given, f"--{option}")
    if args.html is not None:
        html = Path(args.html)
    polyline = None
    if args.trajectory is not None:
        from boomkit.scene import path_scenes
        from boomkit.targets import read_trajectory

        polyline, q_path, rigid_path = read_trajectory(
            args.trajectory, boom.joint_names, angular(boom), case, args.theory
        )
        for row in (*q_path, *rigid_path):
            boom.check_q(row, args.allow_outside_limits)
        scenes = path_scenes(
            boom, polyline, q_path, rigid_path, case, args.frame, args.theory,
            args.exaggerate, args.camera,
        )  # fmt: skip
        bar.update()
        shown = None
    else:
        poses = [joint_values(boom, args, q) for q in args.q]
        scenes = []
        for q in poses:
            state, comp = pose_and_command(boom, args, q, case)
            scenes.append(build_scene(boom, state, comp, args.exaggerate, args.camera))
            bar.update()
        shown = [list(q) for q in args.q] if not args.rad else None
    with Viewer(package_dirs=args.package_dir) as viewer:
        if len(scenes) == 1 and polyline is None:
            viewer.show(boom, scenes[0], None if shown is None else shown[0])
        else:
            viewer.animate(boom, scenes, shown, polyline)
        if html is not None or args.png is not None:
            page = viewer.static_html()
            if html is not None:
                write_atomically(html, page, "the HTML page")
                bar.write(f"wrote {html}", file=sys.stdout)  # the bar cleared first
            if args.png is not None:
                from boomkit.snapshot import render_png

                bar.set_description("view: rendering in Chromium")
                with ticking(bar):  # its time counts on while Chromium renders
                    picture = render_png(page)
                write_atomically(args.png, picture, "the picture")
                bar.update()
                bar.close()
                print(f"wrote {args.png}")
            return 0
        # Ctrl-C even when started in the background (where SIGINT is inherited as
        # ignored), and SIGTERM alike, end the wait so the server is stopped too. Both
        # are in place before the line that says to press Ctrl-C, so the line holds.
        signal.signal(signal.SIGINT, signal.default_int_handler)
        signal.signal(signal.SIGTERM, lambda *_: sys.exit(0))
        try:
            print(f"{viewer.url}")
            print(f"meshcat server pid {viewer.server_pid}; press Ctrl-C to stop", flush=True)
            if not args.no_browser:
                webbrowser.open(viewer.url, new=2)
            while True:
                signal.pause()
        except KeyboardInterrupt:
            print("stopped", flush=True)
    return 0
