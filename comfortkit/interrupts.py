"""Ctrl-C and SIGTERM that never land while the main thread holds a lock a worker thread needs.

Python raises a signal's exception at whatever bytecode the main thread is on; one that lands just
after ``with lock:`` took the lock, before its block began, leaves the lock held (CPython issue
29988). A Future's lock taken that way blocks the worker thread that finishes the Future, and the
shutdown that joins that thread waits for ever. The main thread therefore touches Futures inside
``deferred()``, where a signal is held back and raised as the block ends, and waits for them with
``as_completed``, whose waits are short and deferred.
"""

from __future__ import annotations

import concurrent.futures
import threading
from collections.abc import Iterable, Iterator
from concurrent.futures import Future
from contextlib import contextmanager

POLL_S = 0.2
"""Longest wait for a Future with signals held back: how late Ctrl-C may be raised during a wait."""

_deferring = 0
_held = False


def interrupt() -> None:
    """What the command's SIGINT and SIGTERM handlers do: KeyboardInterrupt now, or as ``deferred()`` ends."""
    global _held
    if _deferring:
        _held = True
        return
    raise KeyboardInterrupt


@contextmanager
def deferred() -> Iterator[None]:
    """A block of the main thread in which ``interrupt()`` waits for the block's end (nests). Elsewhere (code
    that also runs on a worker thread, e.g. the anaglyph on the render thread) it does nothing: signals only
    ever reach the main thread."""
    global _deferring, _held
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    _deferring += 1
    try:
        yield
    finally:
        _deferring -= 1
        if not _deferring and _held:
            _held = False
            raise KeyboardInterrupt


def as_completed(futures: Iterable[Future]) -> Iterator[Future]:
    """``concurrent.futures.as_completed``, waiting POLL_S at a time inside ``deferred()``."""
    waiting = set(futures)
    while waiting:
        with deferred():
            done, waiting = concurrent.futures.wait(
                waiting, timeout=POLL_S, return_when=concurrent.futures.FIRST_COMPLETED
            )
        yield from done
