"""A picture of a scene: the static HTML page rendered in headless Chromium, as PNG.

Uses Playwright to drive the system's Chromium (Debian's ``chromium``; never a browser
that Playwright downloads). Both are needed only for ``boomkit view --png``.
"""

from __future__ import annotations

import os
import resource
import shutil
import subprocess
import tempfile
import time
from pathlib import Path

from boomkit.errors import BoomkitError
from boomkit.extras import need
from boomkit.files import scratch_folder

__all__ = ["render_allowance", "render_png"]

#: Chromium's flags for a headless machine without a network (see the manual's viewer page).
CHROMIUM_ARGS = [
    "--no-sandbox",
    "--disable-gpu",
    "--disable-quic",
    "--no-first-run",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
]


#: The environment variable naming the browser to render with.
CHROMIUM_VARIABLE = "BOOMKIT_CHROMIUM"
#: How long the browser named there may take to say its version [s].
VERSION_TIMEOUT = 30.0


def _chromium() -> str:
    """The browser to render with: the one ``BOOMKIT_CHROMIUM`` names, else the system's.

    A browser named there is the one used, or the command refuses: never another one
    in its place. It must be an executable that answers ``--version``.

    Raises:
        BoomkitError: ``BOOMKIT_CHROMIUM`` names no executable, or one that fails at
            once; or, unset, no Chromium is installed.
    """
    given = os.environ.get(CHROMIUM_VARIABLE, "")
    if given:
        found = shutil.which(given)
        if found is None:
            raise BoomkitError(
                f"{CHROMIUM_VARIABLE}={given}: no such executable; set it to Chromium's path "
                "(e.g. /usr/bin/chromium), or unset it to use the system's"
            )
        try:
            done = subprocess.run(
                [found, "--version"],
                stdin=subprocess.DEVNULL,
                capture_output=True,
                timeout=VERSION_TIMEOUT,
                check=False,
            )
        except subprocess.TimeoutExpired:
            return found  # slow to answer, but running: the render's own timeouts apply
        except OSError as exc:
            raise BoomkitError(
                f"the browser at {CHROMIUM_VARIABLE} ({found}) cannot be run ({exc.strerror}); "
                "set it to Chromium's path, or unset it"
            ) from None
        if done.returncode != 0:
            raise BoomkitError(
                f"the browser at {CHROMIUM_VARIABLE} ({found}) exited at once with status "
                f"{done.returncode} (asked for its --version); set it to Chromium's path, or "
                "unset it"
            )
        return found
    for candidate in ("/usr/bin/chromium", "chromium"):
        if found := shutil.which(candidate):
            return found
    raise BoomkitError(
        f"--png needs Chromium (apt-get install chromium, or set {CHROMIUM_VARIABLE} to its path)"
    )


#: How long Chromium may take to start [ms]. Playwright would wait without end for a
#: browser that crashed while starting (it does under `ulimit -v` below about 90 GiB:
#: its JavaScript heaps reserve address space up front).
LAUNCH_TIMEOUT_MS = 20_000


def _address_limit() -> str | None:
    """This process's address-space limit (`ulimit -v`) in words, or None if unlimited."""
    soft, _ = resource.getrlimit(resource.RLIMIT_AS)
    if soft == resource.RLIM_INFINITY:
        return None
    return f"{soft / 2**30:.3g} GiB"


#: The longest temporary folder Chromium's own files go into: it makes sockets there
#: (``.org.chromium.Chromium.XXXXXX/SingletonSocket``), and a socket's path is at most
#: 107 bytes; a longer one makes Chromium close at once.
SHORT_PATH = 60


def _scratch_parent() -> str | None:
    """Where the scratch folder goes: the temporary folder, or ``/tmp`` if that is long."""
    here = tempfile.gettempdir()
    if len(here) + len("/boomkit-png-XXXXXXXX") <= SHORT_PATH:
        return None
    for short in ("/tmp", "/var/tmp", "/dev/shm"):
        if Path(short).is_dir() and os.access(short, os.W_OK | os.X_OK):
            return short
    return None


#: The time a scene may take to render [s]: this much for any page, and ...
RENDER_BASE_S = 30.0
#: ... this much more for every megabyte of drawing commands in it (meshcat's viewer
#: itself, in every page, not counted). A pose of the 24 m boom is 0.4 MB and renders
#: in about 4 s on two cores; an animation of 24 keyframes is 9 MB and takes 40 s.
RENDER_PER_MB_S = 10.0
#: What every meshcat page holds whatever its scene: the viewer's own code [bytes].
VIEWER_CODE_BYTES = 860_000


#: What a render waits for first (its own timeout, LAUNCH_TIMEOUT_MS).
STARTING = "Chromium to start"


def render_allowance(html: str) -> tuple[float, float]:
    """How long the page ``html`` may take to render [s], and its scene's size [MB]."""
    scene_mb = max(len(html.encode("utf-8")) - VIEWER_CODE_BYTES, 0) / 1e6
    return RENDER_BASE_S + RENDER_PER_MB_S * scene_mb, scene_mb


def render_png(
    html: str, width: int = 1280, height: int = 800, allowance_s: float | None = None
) -> bytes:
    """The page ``html`` (a meshcat static export) as it renders, in PNG bytes.

    Args:
        html: the page.
        width: the picture's width [px].
        height: its height [px].
        allowance_s: how long loading the page and drawing its first frame may take
            together [s]; :func:`render_allowance` when ``None`` (it grows with the scene).

    Raises:
        BoomkitError: Playwright or Chromium is missing, or the page does not render
            (within the allowance: the message says what was waited for, the scene's
            size and the allowance).
    """
    need("playwright")
    from playwright.sync_api import Error, sync_playwright
    from playwright.sync_api import TimeoutError as PlaywrightTimeout

    allowed, scene_mb = render_allowance(html)
    if allowance_s is not None:
        allowed = allowance_s
    executable = _chromium()
    stage = STARTING
    started = time.monotonic()

    def left_ms() -> float:
        return max(1.0, 1000.0 * (allowed - (time.monotonic() - started)))

    with scratch_folder("boomkit-png-", _scratch_parent()) as scratch:
        page_file = Path(scratch) / "scene.html"
        page_file.write_text(html, encoding="utf-8")
        try:
            with sync_playwright() as p:
                context = p.chromium.launch_persistent_context(
                    str(Path(scratch) / "profile"),
                    executable_path=executable,
                    headless=True,
                    args=CHROMIUM_ARGS,
                    viewport={"width": width, "height": height},
                    timeout=LAUNCH_TIMEOUT_MS,
                    # Chromium's own temporary files go into the scratch folder too, so
                    # that one removal takes all, however Chromium was stopped.
                    env={**os.environ, "TMPDIR": str(scratch)},
                )
                try:
                    # The allowance is for the page, not for Chromium's start.
                    started = time.monotonic()
                    page = context.new_page()
                    stage = "the page to load (its drawing commands to run)"
                    page.goto(page_file.as_uri(), timeout=left_ms())
                    stage = "the first frame to be drawn"
                    page.wait_for_function(
                        "() => window.viewer && viewer.needs_render === false",
                        timeout=left_ms(),
                    )
                    page.wait_for_timeout(300)
                    stage = "the screenshot"
                    return page.screenshot(timeout=left_ms())
                finally:
                    context.close()
        except Error as exc:
            if isinstance(exc, PlaywrightTimeout) and stage != STARTING:
                rule = (
                    f"{RENDER_BASE_S:g} s and {RENDER_PER_MB_S:g} s per MB"
                    if allowance_s is None
                    else "as given"
                )
                raise BoomkitError(
                    f"--png: Chromium rendered too slowly: still waiting for {stage} after "
                    f"{time.monotonic() - started:.1f} s, the allowance for a scene of "
                    f"{scene_mb:.1f} MB ({allowed:.3g} s: {rule}); try again when the machine "
                    "is less busy"
                ) from None
            first = str(exc).strip().splitlines()[0] if str(exc).strip() else "no message"
            limit = _address_limit()
            if limit is not None and "launch" in first:
                raise BoomkitError(
                    f"--png: Chromium did not start ({first}); this process may reserve only "
                    f"{limit} of address space (ulimit -v) and Chromium reserves more: "
                    "raise the limit (ulimit -v unlimited)"
                ) from None
            raise BoomkitError(f"--png: Chromium could not render the scene ({first})") from None
