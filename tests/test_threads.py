"""mapped_ahead: work on one worker thread, results in order, errors at their item, nothing left running."""

from __future__ import annotations

import threading
import time

import pytest

from comfortkit.runtime.threads import mapped_ahead


def test_results_come_in_order_computed_on_the_worker_thread_while_items_are_drawn_here():
    drawn_on, run_on = [], []

    def items():
        for i in range(8):
            drawn_on.append(threading.current_thread().name)
            yield i

    def square(i):
        run_on.append(threading.current_thread().name)
        time.sleep(0.02 * (i % 3))  # uneven work: order must not follow completion
        return i * i

    assert list(mapped_ahead(square, items(), 2, "test-ahead")) == [i * i for i in range(8)]
    assert set(drawn_on) == {threading.main_thread().name}
    assert len(run_on) == 8 and all(name.startswith("test-ahead") for name in run_on)


def test_the_worker_is_at_most_ahead_items_beyond_the_caller():
    started = []

    def record(i):
        started.append(i)
        return i

    results = mapped_ahead(record, range(100), 3, "test-ahead")
    assert next(results) == 0
    time.sleep(0.1)
    assert max(started) <= 3  # item 0 handed over, items 1..3 submitted: nothing further
    results.close()


def test_an_error_is_raised_at_its_item_and_the_items_behind_it_are_not_run():
    run = []

    def fail_at_two(i):
        run.append(i)
        if i == 2:
            raise ValueError("frame 2 is broken")
        time.sleep(0.05)
        return i

    got = []
    with pytest.raises(ValueError, match="frame 2 is broken"):
        for value in mapped_ahead(fail_at_two, range(50), 2, "test-ahead"):
            got.append(value)
    assert got == [0, 1]
    assert max(run) <= 4, "items submitted behind the failure were cancelled, not run"


def test_opencv_threads_limits_opencv_inside_the_block_and_restores_it_after_even_on_an_error():
    import cv2

    from comfortkit.runtime.threads import opencv_threads

    before = cv2.getNumThreads()
    with pytest.raises(RuntimeError, match="inside"):
        with opencv_threads(1):
            assert cv2.getNumThreads() == 1
            raise RuntimeError("inside")
    assert cv2.getNumThreads() == before
    with opencv_threads(before + 8):  # never more than OpenCV was allowed
        assert cv2.getNumThreads() == before
    assert cv2.getNumThreads() == before
