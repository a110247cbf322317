"""A picture of a scene: the static HTML page rendered in headless Chromium, as PNG.

Uses Playwright to drive the system's Chromium (Debian's ``chromium``; never a browser
that Playwright downloads). Both are needed only for ``boomkit view --png``.
"""

from __future__ import annotations

import os
import shutil
import subprocess
import tempfile
from pathlib import Path

from boomkit.errors import BoomkitError
from boomkit.extras import need

__all__ = ["render_png"]

#: Chromium's flags for a headless machine without a network (see the README).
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


def render_png(html: str, width: int = 1280, height: int = 800, timeout_ms: int = 30_000) -> bytes:
    """The page ``html`` (a meshcat static export) as it renders, in PNG bytes.

    Raises:
        BoomkitError: Playwright or Chromium is missing, or the page does not render.
    """
    need("playwright")
    from playwright.sync_api import Error, sync_playwright

    executable = _chromium()
    with tempfile.TemporaryDirectory(prefix="boomkit-png-") as scratch:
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
                )
                try:
                    page = context.new_page()
                    page.goto(page_file.as_uri(), timeout=timeout_ms)
                    page.wait_for_function(
                        "() => window.viewer && viewer.needs_render === false",
                        timeout=timeout_ms,
                    )
                    page.wait_for_timeout(300)
                    return page.screenshot()
                finally:
                    context.close()
        except Error as exc:
            first = str(exc).strip().splitlines()[0] if str(exc).strip() else "no message"
            raise BoomkitError(f"--png: Chromium could not render the scene ({first})") from None
