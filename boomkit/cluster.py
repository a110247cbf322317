"""Dask: reach a scheduler, and map work over its workers in order, a few tasks in flight.

Everything boomkit runs on a cluster — a study's chunks, :meth:`boomkit.Boom.study`'s
chunks, a sweep's designs — goes through :func:`ordered_map`: what every task shares is
sent to every worker once, the items go out and the results come back one by one, in
the items' order, with at most a few tasks per worker thread outstanding (bounded
memory however long the work). Dask reschedules the tasks of a worker that dies, and
retries a task that fails; closing the iterator (Ctrl-C) cancels what is outstanding.
"""

from __future__ import annotations

import contextlib
import importlib
import itertools
import pickle
import re
import socket
import struct
import sys
import threading
import time
from collections import deque
from collections.abc import Callable, Generator, Iterable
from typing import Any

from boomkit.errors import BoomkitError, SchedulerError
from boomkit.extras import need

__all__ = [
    "CHUNKS_PER_TASK",
    "CONNECT_TIMEOUT",
    "RETRIES",
    "connect",
    "ordered_map",
    "parse_address",
    "probe",
]

#: How long to try to reach a scheduler before giving up [s].
CONNECT_TIMEOUT = 5
#: Retries of a task that fails on a worker (one that died is rescheduled anyway).
RETRIES = 3
#: Tasks in flight per worker thread.
PER_THREAD = 2
#: Chunks of poses a task takes (a thousand poses cost a worker about what a task costs
#: the scheduler); the chunks, and so the rows and noise draws, stay those of one process.
CHUNKS_PER_TASK = 8


#: Most bytes a scheduler's greeting may take: a few dozen in practice; a length
#: beyond this is not Dask's protocol (an HTTP reply read as a length is exabytes).
MAX_GREETING = 1 << 16
#: SCHEME://HOST:PORT, the host a name, an IPv4 address or a bracketed IPv6 one.
_ADDRESS = re.compile(r"(tcp|tls|ws|wss)://(\[[0-9a-fA-F:.]+\]|[^:/\s\[\]@?#]+):(\d{1,5})")


def parse_address(address: object) -> tuple[str, str, int]:
    """The scheme, host and port of a scheduler's address ``SCHEME://HOST:PORT``.

    Raises:
        SchedulerError: not such an address (one line, naming what would be right).
    """
    found = _ADDRESS.fullmatch(address) if isinstance(address, str) else None
    if not found or not 0 < int(found.group(3)) < 65536:
        shown = " ".join(repr(address).split())
        shown = shown if len(shown) <= 80 else shown[:77] + "..."
        raise SchedulerError(
            str(address),
            f"--scheduler {shown} is not a scheduler's address; give tcp://HOST:PORT "
            "(what `dask scheduler` prints, e.g. tcp://10.0.0.5:8786)",
        )
    return found.group(1), found.group(2).strip("[]"), int(found.group(3))


def _frame(distributed: Any, message: dict) -> bytes:
    """``message`` as Dask's TCP comm writes it: a length [bytes], then packed frames."""
    packed = distributed.protocol.utils.pack_frames(distributed.protocol.dumps(message))
    return struct.pack("Q", len(packed)) + packed


def _read(sock: socket.socket, count: int, deadline: float, partial: bool = False) -> bytes:
    """``count`` bytes from ``sock`` by ``deadline`` (fewer if it closes first).

    Raises:
        TimeoutError: the deadline passed first, unless ``partial`` (what came is returned).
    """
    data = bytearray()
    while len(data) < count:
        left = deadline - time.monotonic()
        try:
            if left <= 0:
                raise TimeoutError
            sock.settimeout(left)
            part = sock.recv(count - len(data))
        except TimeoutError:
            if partial:
                break
            raise
        if not part:
            break
        data += part
    return bytes(data)


def _not_dask(address: str, sent: bytes) -> SchedulerError:
    """The refusal of a peer that answered, but not as Dask (an HTTP server named as one)."""
    if sent[:5] in (b"HTTP/", b"<!DOC", b"<html", b"<HTML"):
        what = (
            "an HTTP server answers there, not a Dask scheduler (the dashboard's port, 8787, "
            "rather than the scheduler's, 8786?)"
        )
    else:
        what = f"what answers there does not speak Dask's protocol (it sent {sent[:16]!r})"
    return SchedulerError(address, f"{address}: {what}; {_GIVE}")


#: What every refusal of a wrong endpoint ends with.
_GIVE = "give the scheduler's address (what `dask scheduler` prints)"
_START = "start one with `dask scheduler` and workers with `dask worker ADDRESS`"
#: Our side of Dask's handshake (what ``Comm.handshake_info`` says, uncompressed).
_HELLO = {
    "compression": None,
    "python": tuple(sys.version_info)[:3],
    "pickle-protocol": pickle.HIGHEST_PROTOCOL,
}


def probe(address: str, deadline: float) -> None:
    """Check by ``deadline`` [s, monotonic] that a Dask scheduler answers at ``address``.

    A raw TCP connection rather than ``distributed``'s comm, whose handshake read has
    no timeout and whose frame read allocates whatever length the peer's first bytes
    say: the two sides greet each other (Dask's handshake, a length-prefixed msgpack
    message each way, ours first so that an HTTP server answers too); a scheduler's
    greeting comes at once and is small. Every other scheme (``tls``, ``ws``) is only
    checked to accept a connection.

    Raises:
        SchedulerError: nothing listens there, or what does is no Dask scheduler.
    """
    scheme, host, port = parse_address(address)
    try:
        sock = socket.create_connection((host, port), timeout=max(deadline - time.monotonic(), 0))
    except TimeoutError:
        raise SchedulerError(
            address,
            f"cannot reach the Dask scheduler at {address}: no answer within "
            f"{CONNECT_TIMEOUT} s; {_START}",
        ) from None
    except OSError as exc:
        reason = exc.strerror or str(exc) or type(exc).__name__
        raise SchedulerError(
            address, f"cannot reach the Dask scheduler at {address} ({reason}); {_START}"
        ) from None
    with sock:
        if scheme != "tcp":
            return
        distributed = need("distributed")
        importlib.import_module("distributed.protocol.utils")  # pack_frames, unpack_frames
        head = body = b""
        try:
            sock.settimeout(max(deadline - time.monotonic(), 0.001))
            sock.sendall(_frame(distributed, _HELLO))
            head = _read(sock, 8, deadline)
            if len(head) == 8:
                (size,) = struct.unpack("Q", head)
                if not 0 < size <= MAX_GREETING:
                    # Not a length: what follows says what it is (no more is waited for).
                    rest = _read(sock, 56, min(deadline, time.monotonic() + 0.2), partial=True)
                    raise _not_dask(address, head + rest)
                body = _read(sock, size, deadline)
        except TimeoutError:
            raise SchedulerError(
                address,
                f"{address}: what listens there said nothing within {CONNECT_TIMEOUT} s, where "
                f"a Dask scheduler greets at once: not a scheduler (or one too busy); {_GIVE}",
            ) from None
        except OSError:  # reset, broken pipe: closed as soon as it accepted, or midway
            pass
        if not head:
            raise SchedulerError(
                address,
                f"{address}: what listens there closed the connection without a word: not a "
                f"Dask scheduler; {_GIVE}",
            )
        if len(head) < 8:
            raise _not_dask(address, head)
        try:
            frames, missing = distributed.protocol.utils.unpack_frames(body, partial=True)
            greeting = distributed.protocol.loads(frames, deserialize=False)
            valid = not missing and isinstance(greeting, dict) and "python" in greeting
        except Exception:  # noqa: BLE001 -- any garbage is the same answer
            valid = False
        if not valid:
            raise _not_dask(address, head + body)


def _new_client(distributed: Any, address: str, timeout: float) -> Any:
    """A ``distributed.Client`` of ``address``, or its error with the client closed.

    Made in two steps so that a client whose start fails is in hand: closed here, it
    raises no ``Client.__del__`` traceback when collected.
    """
    client = distributed.Client.__new__(distributed.Client)
    try:
        client.__init__(address, timeout=f"{timeout:.3f}s", set_as_default=False)
    except BaseException:
        _drop(client)
        raise
    return client


def _drop(client: Any) -> None:
    """Close a client that may never have started, quietly and without waiting long."""
    with contextlib.suppress(Exception):
        if getattr(client, "status", None) == "running":
            client.close(timeout=1)
    with contextlib.suppress(Exception):
        client._loop_runner.stop(timeout=1)
    # What its __del__ reads: a closed client closes nothing more.
    with contextlib.suppress(Exception):
        client.status = "closed"


def connect(address: str) -> Any:
    """A ``distributed.Client`` of the scheduler at ``address``, with workers.

    Within :data:`CONNECT_TIMEOUT` whatever is at the address: it is first probed
    (:func:`probe`), then the client is made; past the deadline the attempt is left to
    end on its own (its client then closed) and refused.

    Raises:
        SchedulerError: a malformed address, nothing listening, something that is not
            a Dask scheduler, a scheduler that does not answer in time, or one without
            workers.
    """
    distributed = need("distributed")
    parse_address(address)
    deadline = time.monotonic() + CONNECT_TIMEOUT
    outcome: dict[str, Any] = {}
    lock = threading.Lock()

    def attempt() -> None:
        try:
            probe(address, deadline)
            client = _new_client(distributed, address, max(deadline - time.monotonic(), 0.5))
        except BaseException as exc:  # noqa: BLE001 -- handed to the caller's thread
            outcome["error"] = exc
            return
        try:
            threads = client.nthreads()
        except BaseException as exc:  # noqa: BLE001 -- as above
            _drop(client)
            outcome["error"] = exc
            return
        with lock:
            if outcome.get("abandoned"):
                _drop(client)
            else:
                outcome["client"], outcome["threads"] = client, threads

    worker = threading.Thread(target=attempt, name="boomkit-connect", daemon=True)
    worker.start()
    try:
        worker.join(max(deadline - time.monotonic(), 0) + 1.0)
    finally:
        # A Ctrl-C, or the deadline: whatever the attempt still makes is closed by it.
        with lock:
            if "client" not in outcome and "error" not in outcome:
                outcome["abandoned"] = True
    error = outcome.get("error")
    if outcome.get("abandoned"):
        raise SchedulerError(
            address,
            f"the Dask scheduler at {address} did not take a client within {CONNECT_TIMEOUT} s "
            "(not a Dask scheduler, or a TLS one without certificates?); give the "
            "scheduler's address",
        )
    if isinstance(error, SchedulerError):
        raise error
    if error is not None:
        reason = " ".join(str(error).split()) or type(error).__name__
        hint = (
            "; set Dask's TLS configuration (distributed.comm.tls.*) or use tcp://"
            if "TLS" in reason or "ssl" in reason.lower()
            else "; start one with `dask scheduler` and workers with `dask worker ADDRESS`"
        )
        raise SchedulerError(
            address, f"cannot reach the Dask scheduler at {address} ({reason}){hint}"
        ) from None
    client = outcome["client"]
    if not outcome["threads"]:
        _drop(client)
        raise SchedulerError(
            address,
            f"the Dask scheduler at {address} has no workers; start some with "
            f"`dask worker {address}`",
        )
    return client


def _run(func: Callable[..., Any], shared: Any, items: list[tuple]) -> list[Any]:
    """One task: ``func(shared, *item)`` for a few consecutive items."""
    return [func(shared, *item) for item in items]


def ordered_map(
    client: Any,
    func: Callable[..., Any],
    shared: Any,
    items: Iterable[tuple],
    per_task: int = 1,
) -> Generator[Any, None, None]:
    """``func(shared, *item)`` for every item, on the cluster, yielded in the items' order.

    Args:
        client: a ``distributed.Client``.
        func: a module-level function (the workers import it).
        shared: what every task takes first; sent to every worker once.
        items: the other arguments of each call.
        per_task: consecutive items one task takes: a task costs the scheduler
            milliseconds, so cheap items go several to a task.
    """
    threads = sum(client.nthreads().values())
    if not threads:
        raise BoomkitError("the Dask cluster has no workers")
    [remote] = client.scatter([shared], broadcast=True, hash=False)
    futures: deque[Any] = deque()
    pending = iter(items)

    def submit() -> None:
        group = list(itertools.islice(pending, per_task))
        if group:
            futures.append(client.submit(_run, func, remote, group, retries=RETRIES, pure=False))

    try:
        for _ in range(PER_THREAD * threads):
            submit()
        while futures:
            results = futures[0].result()
            futures.popleft()
            submit()
            yield from results
    finally:
        if futures:
            client.cancel(list(futures))
