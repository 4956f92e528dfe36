"""Work overlapped on one worker thread, results in order: the main thread decodes and encodes while the worker
converts and shifts (render/rerender.py); OpenCV's own worker threads limited for a stretch of work."""

from __future__ import annotations

import contextlib
import os
from collections import deque
from collections.abc import Callable, Generator, Iterable, Iterator
from concurrent.futures import Future, ThreadPoolExecutor
from typing import TypeVar

from comfortkit.runtime.interrupts import deferred

Item = TypeVar("Item")
Result = TypeVar("Result")


def mapped_ahead(
    function: Callable[[Item], Result], items: Iterable[Item], ahead: int, thread_name: str
) -> Generator[Result, None, None]:
    """``map(function, items)`` with ``function`` run on one worker thread, at most ``ahead`` items ahead of the
    one the caller has; ``items`` are drawn on the caller's thread. An exception of ``function`` is raised here at
    its item; closed early (``contextlib.closing``), the items not yet begun are cancelled and the running one
    finishes before the close returns."""
    pending: deque[Future[Result]] = deque()
    with ThreadPoolExecutor(max_workers=1, thread_name_prefix=thread_name) as worker:
        try:
            for item in items:
                with deferred():  # the pool's and the Futures' locks are shared with the worker
                    pending.append(worker.submit(function, item))
                while len(pending) > ahead:
                    yield _result(pending.popleft())
            while pending:
                yield _result(pending.popleft())
        finally:
            with deferred():
                for future in pending:
                    future.cancel()


def _result(future: Future[Result]) -> Result:
    with deferred():
        return future.result()


def usable_cores() -> int:
    """The cores this process may run on (its CPU affinity where the system has one)."""
    return len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else os.cpu_count() or 1


@contextlib.contextmanager
def opencv_threads(count: int) -> Iterator[None]:
    """OpenCV's functions split over at most ``count`` threads (1: each runs on its calling thread) inside the
    block, as before after it; never more than OpenCV was allowed already (OPENCV_FOR_THREADS_NUM, an earlier
    setNumThreads)."""
    import cv2

    before = cv2.getNumThreads()
    cv2.setNumThreads(max(1, min(count, before)))
    try:
        yield
    finally:
        cv2.setNumThreads(before)
