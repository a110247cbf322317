"""A batch's products run on one BLAS thread; the caller's setting comes back after."""

from __future__ import annotations

import threading

import numpy as np
import pytest
from threadpoolctl import ThreadpoolController

import boomkit
from boomkit import threads
from boomkit.deflection import Engine
from boomkit.threads import BATCH, one_blas_thread

pytestmark = pytest.mark.skipif(
    not ThreadpoolController().select(user_api="blas").lib_controllers,
    reason="numpy's BLAS is not one threadpoolctl controls",
)


def _blas_threads() -> list[int]:
    """The thread count of every BLAS library loaded."""
    return [c.num_threads for c in ThreadpoolController().select(user_api="blas").lib_controllers]


@pytest.fixture
def two_threads():
    """BLAS set to two threads for the test (so that one is a change), restored after."""
    with ThreadpoolController().limit(limits=2, user_api="blas"):
        if set(_blas_threads()) != {2}:
            pytest.skip("this BLAS does not take two threads")
        yield


def _poses(boom: boomkit.Boom, n: int) -> np.ndarray:
    rng = np.random.default_rng(7)
    lo, hi = np.maximum(boom.lower, -np.pi), np.minimum(boom.upper, np.pi)
    return rng.uniform(lo, hi, (n, lo.size))


def test_a_batch_runs_on_one_thread_and_the_setting_comes_back(two_threads):
    """Inside a batch BLAS has one thread; after it, the two it had."""
    with one_blas_thread(BATCH):
        assert set(_blas_threads()) == {1}
    assert set(_blas_threads()) == {2}


def test_a_small_batch_is_left_alone(two_threads):
    """Below BATCH poses (a single pose, a solver's few) the setting is not touched."""
    with one_blas_thread(BATCH - 1):
        assert set(_blas_threads()) == {2}


def test_nested_batches_restore_when_the_outermost_ends(two_threads):
    """A batch inside a batch (a solver's study) keeps the limit until the outer one ends."""
    with one_blas_thread(BATCH):
        with one_blas_thread(BATCH):
            assert set(_blas_threads()) == {1}
        assert set(_blas_threads()) == {1}
    assert set(_blas_threads()) == {2}
    assert threads._depth == 0


def test_other_threads_are_left_alone(two_threads):
    """A batch off the main thread (a Dask worker's) does not touch the setting."""
    seen: list[list[int]] = []

    def batch() -> None:
        with one_blas_thread(BATCH):
            seen.append(_blas_threads())

    worker = threading.Thread(target=batch)
    worker.start()
    worker.join()
    assert [set(s) for s in seen] == [{2}]
    assert set(_blas_threads()) == {2}


def test_the_setting_comes_back_when_the_batch_raises(two_threads):
    """An error inside the batch still restores the caller's setting."""
    with pytest.raises(RuntimeError), one_blas_thread(BATCH):
        raise RuntimeError("inside the batch")
    assert set(_blas_threads()) == {2}


def test_the_engine_evaluates_a_batch_on_one_thread(boom, monkeypatch, two_threads):
    """Engine.evaluate and .evaluation of a batch compute their responses on one BLAS thread."""
    seen: list[list[int]] = []
    responses = Engine.responses

    def spy(self, *args, **kwargs):
        seen.append(_blas_threads())
        return responses(self, *args, **kwargs)

    monkeypatch.setattr(Engine, "responses", spy)
    boom.engine().evaluate(_poses(boom, BATCH))
    boom.engine().evaluate(_poses(boom, 1))
    boom.engine().evaluation(_poses(boom, BATCH))  # a solver's iterates
    boom.engine().evaluation(_poses(boom, 1))
    assert [set(s) for s in seen] == [{1}, {2}, {1}, {2}]


@pytest.mark.parametrize("theory", ["linear", "second-order"])
def test_one_thread_gives_the_same_numbers(boom, monkeypatch, two_threads, theory):
    """The deflected endpoints of a batch are the same bits on one thread as on two."""
    q = _poses(boom, 4 * BATCH)
    engine = boom.engine(theory=theory)
    one = engine.evaluate(q).endpoint_deflected
    monkeypatch.setattr(threads, "BATCH", 10 * q.shape[0])
    two = engine.evaluate(q).endpoint_deflected
    assert np.array_equal(one, two)
