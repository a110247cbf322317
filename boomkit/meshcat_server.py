"""The meshcat server, bound to the loopback interface and ending with its parent.

meshcat 0.3.2's own server serves HTTP on every interface (only its ZMQ socket is on
127.0.0.1), and runs in a process session of its own, so it outlives a parent that dies
by SIGHUP or SIGKILL. :class:`boomkit.viewer.Viewer` starts this module instead, as
``python -u -m boomkit.meshcat_server``, with a pipe on its standard input: every
listening socket is bound to 127.0.0.1, and when the pipe closes — the parent is gone,
however it ended — the server exits.
"""

from __future__ import annotations

import os
import sys
import threading

__all__ = ["LOOPBACK", "main"]

#: The only address the server listens on.
LOOPBACK = "127.0.0.1"


def _end_with_parent() -> None:
    # Blocks until the parent's end of the pipe closes: it exited, or was killed.
    sys.stdin.buffer.read()
    os._exit(0)


def main() -> None:
    """Serve meshcat on loopback until the parent's pipe closes."""
    import tornado.web
    from meshcat.servers import zmqserver

    listen = tornado.web.Application.listen

    def on_loopback(self, port, address=LOOPBACK, **kwargs):  # type: ignore[no-untyped-def]
        return listen(self, port, address=LOOPBACK, **kwargs)

    tornado.web.Application.listen = on_loopback  # type: ignore[method-assign]
    threading.Thread(target=_end_with_parent, daemon=True).start()
    sys.argv = sys.argv[:1]
    zmqserver.main()


if __name__ == "__main__":
    main()
