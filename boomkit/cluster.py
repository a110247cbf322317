"""Dask: reach a scheduler, and map work over its workers in order, a few tasks in flight.

Everything boomkit runs on a cluster — a study's chunks, :meth:`boomkit.Boom.study`'s
chunks, a sweep's designs — goes through :func:`ordered_map`: what every task shares is
sent to every worker once, the items go out and the results come back one by one, in
the items' order, with at most a few tasks per worker thread outstanding (bounded
memory however long the work). Dask reschedules the tasks of a worker that dies, and
retries a task that fails; closing the iterator (Ctrl-C) cancels what is outstanding.
"""

from __future__ import annotations

import itertools
import re
from collections import deque
from collections.abc import Callable, Generator, Iterable
from typing import Any

from boomkit.errors import BoomkitError
from boomkit.extras import need

__all__ = ["CHUNKS_PER_TASK", "CONNECT_TIMEOUT", "RETRIES", "connect", "ordered_map"]

#: How long to try to reach a scheduler before giving up [s].
CONNECT_TIMEOUT = 5
#: Retries of a task that fails on a worker (one that died is rescheduled anyway).
RETRIES = 3
#: Tasks in flight per worker thread.
PER_THREAD = 2
#: Chunks of poses a task takes (a thousand poses cost a worker about what a task costs
#: the scheduler); the chunks, and so the rows and noise draws, stay those of one process.
CHUNKS_PER_TASK = 8


def connect(address: str) -> Any:
    """A ``distributed.Client`` of the scheduler at ``address``, with workers.

    Raises:
        BoomkitError: a malformed address, a scheduler that does not answer, or one
            without workers.
    """
    distributed = need("distributed")
    found = re.fullmatch(r"(tcp|tls|ws|wss)://(\[[0-9a-fA-F:]+\]|[^:/\s\[\]]+):(\d+)", address)
    if not found or not 0 < int(found.group(3)) < 65536:
        raise BoomkitError(
            f"--scheduler {address!r} is not a scheduler's address; give tcp://HOST:PORT "
            "(what `dask scheduler` prints, e.g. tcp://10.0.0.5:8786)"
        )
    try:
        client = distributed.Client(address, timeout=f"{CONNECT_TIMEOUT}s", set_as_default=False)
    except (OSError, TimeoutError, ValueError, TypeError) as exc:
        raise BoomkitError(
            f"cannot reach the Dask scheduler at {address} ({exc}); start one with "
            "`dask scheduler` and workers with `dask worker ADDRESS`"
        ) from None
    if not client.nthreads():
        client.close()
        raise BoomkitError(
            f"the Dask scheduler at {address} has no workers; start some with "
            f"`dask worker {address}`"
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
