"""Ctrl-C held back while the main thread touches the locks it shares with worker threads."""

from __future__ import annotations

import os
import signal
import threading
import time
from concurrent.futures import ThreadPoolExecutor

import pytest

from comfortkit import interrupts


@pytest.fixture
def handler():
    """SIGINT handled as `comfort` handles it, for the test's duration."""
    previous = signal.signal(signal.SIGINT, lambda signum, frame: interrupts.interrupt())
    yield
    signal.signal(signal.SIGINT, previous)


def test_ctrl_c_inside_deferred_is_raised_as_the_block_ends(handler):
    reached = []
    with pytest.raises(KeyboardInterrupt):
        with interrupts.deferred():
            os.kill(os.getpid(), signal.SIGINT)
            time.sleep(0.05)  # the handler has run by now
            reached.append("the rest of the block")
    assert reached == ["the rest of the block"]
    with pytest.raises(KeyboardInterrupt):
        os.kill(os.getpid(), signal.SIGINT)
        time.sleep(1)  # outside a deferred block: raised at once


def test_as_completed_yields_every_future_and_lets_ctrl_c_through_between_waits(handler):
    with ThreadPoolExecutor(2) as pool:
        futures = [pool.submit(time.sleep, s) for s in (0.3, 0.0, 0.1)]
        assert set(interrupts.as_completed(futures)) == set(futures)
        slow = pool.submit(time.sleep, 3.0)
        started = time.monotonic()
        with pytest.raises(KeyboardInterrupt):
            signal.setitimer(signal.ITIMER_REAL, 0.3)
            previous = signal.signal(signal.SIGALRM, lambda signum, frame: os.kill(os.getpid(), signal.SIGINT))
            try:
                list(interrupts.as_completed([slow]))
            finally:
                signal.signal(signal.SIGALRM, previous)
        assert time.monotonic() - started < 0.3 + 2 * interrupts.POLL_S, "Ctrl-C waited for the Future"


def test_deferred_on_a_worker_thread_does_not_hold_back_the_main_threads_ctrl_c(handler):
    inside, leave = threading.Event(), threading.Event()

    def worker_block():
        with interrupts.deferred():
            inside.set()
            leave.wait(5)

    with ThreadPoolExecutor(1) as pool:
        running = pool.submit(worker_block)
        inside.wait(5)
        try:
            with pytest.raises(KeyboardInterrupt):
                os.kill(os.getpid(), signal.SIGINT)
                time.sleep(1)  # the worker is inside deferred(), the main thread is not: raised at once
        finally:
            leave.set()
        running.result()
