"""What the subcommands share: the parser, number parsers, argument adders, formatting.

Also :func:`run`, the error handling of :func:`boomkit.cli.main`: bad input of any
kind ends in one line on stderr and exit status 2.
"""

from __future__ import annotations

import argparse
import contextlib
import math
import re
import signal
import sys
import threading
from collections.abc import Callable, Iterator, Sequence
from typing import TYPE_CHECKING, Any

import numpy as np

from boomkit.boom import Boom
from boomkit.compensation import Compensation, compensate
from boomkit.defaults import DEFAULT_FRACTIONS
from boomkit.errors import BoomkitError, JointLimitError, PoseError
from boomkit.model import Load
from boomkit.numbers import NEGATIVE, decimal
from boomkit.states import DEFAULT_THEORY, THEORIES, PoseState

if TYPE_CHECKING:
    from tqdm import tqdm

    from boomkit.sensors import SensorSource

#: The boom the examples of every ``--help`` use.
B = "urdf/boom_24m_3r.urdf"

#: Longest error line printed [characters]: a message quoting a megabyte of input is cut.
MAX_MESSAGE = 600


class Parser(argparse.ArgumentParser):
    """Argument parser whose usage errors are one line and exit status 2.

    Negative numbers in e-notation (``--tip-force 0 0 -1e7``) are values, not options.
    """

    def __init__(self, *args: Any, **kwargs: Any) -> None:
        super().__init__(*args, **kwargs)
        self._negative_number_matcher = NEGATIVE

    def error(self, message: str) -> None:  # type: ignore[override]
        """Print one line naming the problem and exit with status 2."""
        self.exit(2, f"{self.prog}: error: {message} (see '{self.prog} --help')\n")


#: A help text that already says its default (``(default: 1/3 2/3 1)``, ``auto (default)``).
_SAYS_DEFAULT = re.compile(r"\bdefault\b|%\(default\)", re.IGNORECASE)


def shown_default(value: object) -> str:
    """A default as the user would type it: ``5`` not ``5.0``, ``paper exact`` not a list."""
    if isinstance(value, list | tuple):
        return " ".join(shown_default(v) for v in value)
    if isinstance(value, float):
        return f"{value:g}"
    if isinstance(value, int) and abs(value) >= 10_000:
        return f"{value:,}"
    return str(value)


class HelpFormatter(argparse.RawDescriptionHelpFormatter):
    """Help that shows each option's default once, as typed, and keeps the examples' lines.

    An option's help ends in ``(default: X)`` unless the help already says its default
    in the user's terms (``default: 1/3 2/3 1``), the option is required, or the
    default means "not given" (``None``, an empty list, a flag's ``False``).
    """

    def _get_help_string(self, action: argparse.Action) -> str | None:
        text = action.help or ""
        default = action.default
        if (
            action.required
            or not action.option_strings
            or default is None
            or default is argparse.SUPPRESS
            or isinstance(default, bool)
            or (isinstance(default, list | tuple) and not default)
            or _SAYS_DEFAULT.search(text)
        ):
            return action.help
        # Escaped: the text goes through %-formatting with the action's fields.
        return f"{text} (default: {shown_default(default).replace('%', '%%')})"

    def _split_lines(self, text: str, width: int) -> list[str]:
        # Never inside a word: 'second-order' is not cut into "'second-" and "order'".
        import textwrap

        return textwrap.wrap(" ".join(text.split()), width, break_on_hyphens=False)


def progress(
    total: float | None,
    desc: str,
    enabled: bool | None = None,
    unit: str = "it",
    leave: bool = True,
) -> tqdm:
    """A progress bar on stderr when it is a terminal; else one that draws nothing.

    Every long command shows its progress through this (``study``, ``path``, ``sweep``,
    ``reach``, ``view --png``): on a terminal a tqdm bar, redrawn at most once a second
    whatever the number of updates; piped or redirected, nothing at all (tqdm's disabled
    bar, whose ``update`` and ``close`` cost nothing). Use it as a context manager, so
    that Ctrl-C and errors close it before their one line.

    Args:
        total: the work planned (``None`` when unknown; ``bar.total`` may be set later).
        desc: what is being done, the bar's label (``"path"``).
        enabled: draw it; ``None`` draws it when stderr is a terminal.
        unit: what is counted (``"sample"``, ``"design"``).
        leave: keep the finished bar on the screen.
    """
    from tqdm import tqdm

    if enabled is None:
        enabled = sys.stderr.isatty()
    return tqdm(
        total=total,
        desc=desc,
        unit=unit,
        disable=not enabled,
        file=sys.stderr,
        mininterval=1.0,
        leave=leave,
        dynamic_ncols=True,
    )


@contextlib.contextmanager
def ticking(bar: tqdm, every: float = 1.0) -> Iterator[None]:
    """Redraw ``bar`` every ``every`` seconds while one blocking call runs (its time grows).

    For work that reports nothing until it is done (Chromium rendering a picture): the
    bar's elapsed time keeps counting, so a slow step is seen to be running.
    """
    if bar.disable:
        yield
        return
    stop = threading.Event()

    def redraw() -> None:
        while not stop.wait(every):
            bar.refresh()

    thread = threading.Thread(target=redraw, name="boomkit-progress", daemon=True)
    thread.start()
    try:
        yield
    finally:
        stop.set()
        thread.join()


def add_command(
    subparsers: Any, name: str, examples: str, func: Callable[..., int]
) -> argparse.ArgumentParser:
    """A subcommand's parser, its examples closing its ``--help``.

    Args:
        subparsers: what :meth:`argparse.ArgumentParser.add_subparsers` returned.
        name: the subcommand; its one line in ``boomkit --help`` is
            :data:`boomkit.cli.SUMMARIES`'s.
        examples: ``examples:`` and one ``boomkit NAME …`` line per example.
        func: the ``cmd_*`` function that runs it.
    """
    from boomkit.cli import SUMMARIES  # the package is loaded before any of its modules

    parser: argparse.ArgumentParser = subparsers.add_parser(
        name, help=SUMMARIES[name], epilog=examples, formatter_class=HelpFormatter
    )
    parser.set_defaults(func=func)
    return parser


def number(text: str) -> float:
    """A command-line number in decimal notation (``1_0`` is not ten)."""
    try:
        return decimal(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"invalid number: '{text}'") from None


def spread(unit: str, zero: bool = False) -> Callable[[str], float]:
    """A command-line standard deviation in ``unit``: a finite number > 0 (≥ 0 if ``zero``).

    The error is argparse's, so it names the option and the value as given (in its own
    unit, not the radians or metres the library takes).
    """

    def parse(text: str) -> float:
        value = number(text)
        if not math.isfinite(value) or value < 0 or (value == 0 and not zero):
            raise argparse.ArgumentTypeError(
                f"'{text}' is no standard deviation: give a number {'≥' if zero else '>'} 0 "
                f"in {unit}"
            )
        return value

    return parse


def seed(text: str) -> int:
    """A random seed: a whole number ≥ 0."""
    try:
        value = int(text)
    except ValueError:
        value = -1
    if value < 0:
        raise argparse.ArgumentTypeError(f"invalid seed: '{text}' (give a whole number ≥ 0)")
    return value


def add_boom_arguments(parser: argparse.ArgumentParser) -> None:
    """The boom: its URDF and ``--beams`` side file."""
    parser.add_argument("urdf", help="boom URDF file")
    parser.add_argument(
        "--beams", metavar="FILE", help="TOML side file of beam properties keyed by link name"
    )


def add_frame_argument(parser: argparse.ArgumentParser) -> None:
    """``--frame``, the endpoint frame."""
    parser.add_argument("--frame", metavar="NAME", help="endpoint frame (default: the boom's tip)")


def add_sensor_positions(parser: argparse.ArgumentParser) -> None:
    """``--at``, where the inclinometers sit on every flexible link."""
    parser.add_argument(
        "--at",
        nargs="+",
        type=number,
        metavar="FRACTION",
        # Not Inclinometers().fractions: its check of the layout would import numpy.ma
        # (np.unique) for every command that has --at.
        default=list(DEFAULT_FRACTIONS),
        help="inclinometer positions as fractions of each link's span (default: 1/3 2/3 1)",
    )


def add_pose_arguments(parser: argparse.ArgumentParser) -> None:
    """One pose (``--q``, ``--rad``) and the endpoint frame; the load case follows."""
    parser.add_argument(
        "--q",
        nargs="+",
        type=number,
        required=True,
        metavar="Q",
        help="one value per joint, in degrees (metres for prismatic joints)",
    )
    parser.add_argument("--rad", action="store_true", help="angles of --q are in radians")
    add_frame_argument(parser)


def add_limits_argument(parser: argparse.ArgumentParser, help: str) -> None:
    """``--allow-outside-limits``, whose ``help`` says what it allows."""
    parser.add_argument("--allow-outside-limits", action="store_true", help=help)


def add_target_arguments(parser: argparse.ArgumentParser, path: bool = False) -> None:
    """What ``reach`` and ``path`` share: ``--pitch``, ``--from``, ``--rad``, the frame.

    Each command's help speaks of itself: ``path`` (``path=True``) says what its
    options do to the waypoints and the samples, ``reach`` what they do to the target.
    """
    pitch = "also the last link's inclination above the horizontal [deg] (how the end hose hangs)"
    parser.add_argument(
        "--pitch", type=number, metavar="DEG",
        help=f"{pitch} at every sample, in place of the waypoints' pitch column"
        if path else f"{pitch} at the target",
    )  # fmt: skip
    parser.add_argument(
        "--from", dest="q_from", nargs="+", type=number, metavar="Q",
        help=("the first sample's reference pose (the answer nearest to it; each later sample "
        "follows the one before)" if path else "reference pose of the redundancy rule (the "
        "answer nearest to it)") + ", one value per joint in degrees (metres for prismatic "
        "joints) (default: the middle of every range)",
    )  # fmt: skip
    angles = "--from, --pitch and --max-joint-step" if path else "--from and --pitch"
    parser.add_argument("--rad", action="store_true", help=f"{angles} are in radians")
    add_frame_argument(parser)


def add_max_poses_argument(parser: argparse.ArgumentParser, what: str) -> None:
    """``--max-poses``: the most pose evaluations (``what`` says of what) a command takes."""
    from boomkit.study import MAX_POSES

    parser.add_argument(
        "--max-poses",
        type=int,
        default=MAX_POSES,
        metavar="N",
        help=f"refuse more {what} than this, counted before any work",
    )


def add_theory_argument(parser: argparse.ArgumentParser, large: bool = True) -> None:
    """``--theory``, and unless ``large`` is false ``--allow-large-deflection``."""
    parser.add_argument(
        "--theory",
        choices=THEORIES,
        default=DEFAULT_THEORY,
        help="statics: 'linear' (loads on the rigid geometry, the paper's) or "
        "'second-order' (equilibrium on the bent boom)",
    )
    if not large:
        return
    parser.add_argument(
        "--allow-large-deflection",
        action="store_true",
        help="compute deflections beyond a quarter of the boom's length instead of refusing "
        "them as a likely unit slip",
    )


def pose_and_command(
    boom: Boom,
    args: argparse.Namespace,
    q: np.ndarray,
    load_case: Load,
    source: SensorSource | None = None,
) -> tuple[PoseState, Compensation]:
    """The pose state and its compensation as the command's options ask (warnings shown)."""
    state = boom.pose(
        q,
        load=load_case,
        frame=args.frame,
        allow_outside_limits=True,
        theory=args.theory,
        allow_large_deflection=args.allow_large_deflection,
    )
    warn_accuracy(state)
    comp = compensate(
        boom,
        q,
        args.method,
        load_case,
        args.frame,
        source=source,
        allow_outside_limits=True,
        theory=args.theory,
        allow_large_deflection=args.allow_large_deflection,
    )
    return state, comp


def warn_accuracy(state: PoseState) -> None:
    """Each of a pose's accuracy warnings as one line on stderr."""
    for line in state.warnings:
        print(f"boomkit: warning: {line}", file=sys.stderr)


def joint_values(
    boom: Boom,
    args: argparse.Namespace,
    values: Sequence[float] | None = None,
    option: str = "--q",
) -> np.ndarray:
    """Joint values as given (``--q`` unless ``values``), in SI units and checked."""
    given = np.asarray(args.q if values is None else values, dtype=float)
    if given.size != len(boom.joint_names):
        raise PoseError(
            f"{option} needs {len(boom.joint_names)} values ({', '.join(boom.joint_names)}), "
            f"got {given.size}"
        )
    if not args.rad:
        given = np.where(angular(boom), np.radians(given), given)
    if hasattr(args, "allow_outside_limits"):
        return boom.check_q(given, args.allow_outside_limits)
    try:
        return boom.check_q(given)
    except JointLimitError as exc:
        # A command without --allow-outside-limits advises what it does take.
        raise JointLimitError(
            exc.joint, exc.value, exc.lower, exc.upper, f"give {option} within the joint ranges"
        ) from None


def target_options(boom: Boom, args: argparse.Namespace) -> tuple[np.ndarray | None, float | None]:
    """``--from`` and ``--pitch`` in SI units."""
    q_from = None
    if args.q_from is not None:
        q_from = joint_values(boom, args, args.q_from, option="--from")
    pitch = None
    if args.pitch is not None:
        pitch = args.pitch if args.rad else math.radians(args.pitch)
    return q_from, pitch


def angular(boom: Boom) -> np.ndarray:
    """Which joints of q are angles (revolute, continuous) rather than lengths."""
    return ~boom.boom_model.prismatic


def to_user(boom: Boom, values: np.ndarray) -> list[str]:
    """Joint values as a user reads them: degrees, or metres for prismatic joints."""
    ang = angular(boom)
    return [
        f"{math.degrees(v):.3f}°" if a else f"{v:.4f} m" for v, a in zip(values, ang, strict=True)
    ]


def run(args: argparse.Namespace) -> int:
    """Run the parsed command; any failure is one line on stderr and its exit status."""
    import warnings

    def one_line(message, category, filename, lineno, file=None, line=None):  # type: ignore[no-untyped-def]
        print(f"boomkit: warning: {message}", file=sys.stderr)

    warnings.showwarning = one_line
    previous_term = None
    if threading.current_thread() is threading.main_thread():
        # SIGTERM ends a command as Ctrl-C does, through every `finally` on the way:
        # scratch files and folders removed (view --png's Chromium profile, a sweep's
        # designs), servers and workers stopped, whole rows kept.
        previous_term = signal.signal(signal.SIGTERM, _terminated)
    try:
        code: int = args.func(args)
        return code
    except BoomkitError as exc:
        message = " ".join(str(exc).split())  # one line, whatever the message holds
        if len(message) > MAX_MESSAGE:
            message = message[: MAX_MESSAGE - 12] + " … (cut)"
        print(f"boomkit: error: {message}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("boomkit: interrupted", file=sys.stderr)
        return 130
    except BrokenPipeError:
        # The reader went away (`boomkit pose … | head`): not an error of ours.
        _silence_stdout()
        return 0
    except OSError as exc:
        # stdout on a full disk or device (`> /dev/full`): one line, and nothing more.
        _silence_stdout()
        print(f"boomkit: error: cannot write the output ({exc.strerror})", file=sys.stderr)
        return 2
    finally:
        if previous_term is not None:
            signal.signal(signal.SIGTERM, previous_term)


def _terminated(signum: int, frame: object) -> None:
    raise KeyboardInterrupt  # handled as Ctrl-C: one line, status 130


def _silence_stdout() -> None:
    """Point stdout at /dev/null, so that the flush at exit cannot fail again."""
    import os

    with contextlib.suppress(OSError, ValueError):
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
