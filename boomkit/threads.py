"""One BLAS thread while the engine evaluates a batch of poses.

A batch's products are tiny per pose but large across poses — every link's fixed
placement applied to n poses as one (4n, 4) @ (4, 4) product, the loads of n poses
through one influence matrix — so they cross OpenBLAS's threshold for threading while
each thread gets a few microseconds of work. Where every core is free that costs
nothing; where another process holds a core (a loaded machine, the workers of a Dask
cluster, each with its own BLAS threads) the threads wait for each other: second-order
studies of the 24 m boom ran 2–2.5× slower with one core busy (74–78 µs a pose with one
thread, 142–189 µs with OpenBLAS's two). One thread is as fast on a quiet machine, and
the numbers are the same (each product's entries are summed in one thread either way).

:func:`one_blas_thread` limits BLAS to one thread for the duration of a batch run by the
main thread and puts the caller's own setting back when the outermost batch ends. Other
threads are left alone: OpenBLAS ignores their setting once the main thread has set its
count (seen with numpy's OpenBLAS 0.3.31), and the threads that run batches off the main
thread — a Dask worker's — already have one BLAS thread (Dask's nanny starts its workers
with ``OPENBLAS_NUM_THREADS=1``). Small batches (below :data:`BATCH` poses: a single pose,
a solver's few) are left alone too: their products never thread, and the limit's own
cost (about 10 µs) would show.
"""

from __future__ import annotations

import threading
from collections.abc import Iterator
from contextlib import contextmanager
from typing import Any

__all__ = ["BATCH", "one_blas_thread"]

#: Poses from which a batch runs its products on one BLAS thread.
BATCH = 64

_depth = 0
_controller: Any = None
_limit: Any = None


@contextmanager
def one_blas_thread(poses: int) -> Iterator[None]:
    """Run the block on one BLAS thread if the main thread evaluates ≥ :data:`BATCH` poses.

    Re-entrant: the outermost batch sets the limit and restores, when it ends, what was
    set before (the caller's setting, untouched).

    Args:
        poses: how many poses the block evaluates at once.
    """
    global _depth, _controller, _limit
    if poses < BATCH or threading.current_thread() is not threading.main_thread():
        yield
        return
    if _depth == 0:
        if _controller is None:
            # Imported here: a single pose (``boomkit pose``) never loads it.
            from threadpoolctl import ThreadpoolController

            _controller = ThreadpoolController()
        _limit = _controller.limit(limits=1, user_api="blas")
    _depth += 1
    try:
        yield
    finally:
        _depth -= 1
        if _depth == 0:
            _limit.restore_original_limits()
            _limit = None
