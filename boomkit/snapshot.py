"""A picture of a scene: the static HTML page rendered in headless Chromium, as PNG.

Uses Playwright to drive the system's Chromium (Debian's ``chromium``; never a browser
that Playwright downloads). Both are needed only for ``boomkit view --png``.
"""

from __future__ import annotations

import os
import resource
import shutil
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


def _chromium() -> str:
    for candidate in (os.environ.get("BOOMKIT_CHROMIUM"), "/usr/bin/chromium", "chromium"):
        if candidate and (found := shutil.which(candidate)):
            return found
    raise BoomkitError(
        "--png needs Chromium (apt-get install chromium, or set BOOMKIT_CHROMIUM to its path)"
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
                    timeout=LAUNCH_TIMEOUT_MS,
                    # Chromium's own temporary files go into the scratch folder too, so
                    # that one removal takes all, however Chromium was stopped.
                    env={**os.environ, "TMPDIR": scratch},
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
            limit = _address_limit()
            if limit is not None and "launch" in first:
                raise BoomkitError(
                    f"--png: Chromium did not start ({first}); this process may reserve only "
                    f"{limit} of address space (ulimit -v) and Chromium reserves more: "
                    "raise the limit (ulimit -v unlimited)"
                ) from None
            raise BoomkitError(f"--png: Chromium could not render the scene ({first})") from None
