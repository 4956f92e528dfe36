"""Ctrl-C and SIGTERM that never land while the main thread holds a lock a worker thread needs.

Python raises a signal's exception at whatever bytecode the main thread is on; one that lands just
after ``with lock:`` took the lock, before its block began, leaves the lock held (CPython issue
29988). A Future's lock taken that way blocks the worker thread that finishes the Future, and the
shutdown that joins that thread waits for ever. The main thread therefore touches Futures inside
``deferred()``, where a signal is held back and raised as the block ends, and waits for them with
``as_completed``, whose waits are short and deferred.

A stop request is also recorded, so that it is never lost: where CPython calls code whose exceptions it
ignores (a weakref callback or finaliser, ``__del__``: matplotlib's clean-up runs there) it prints "Exception
ignored in ..." and goes on, dropping the KeyboardInterrupt the handler raised. The recorded request is raised
again at the next safe point (``check()``: the long loops, every output's rename, a ``deferred()`` block's end)
and sets the exit status the command's top level gives it (``consume()``); ``unraisable_hook`` keeps CPython's
report of the dropped one off stderr.
"""

from __future__ import annotations

import concurrent.futures
import signal
import sys
import threading
from collections.abc import Iterable, Iterator
from concurrent.futures import Future
from contextlib import contextmanager
from types import FrameType

POLL_S = 0.2
"""Longest wait for a Future with signals held back: how late Ctrl-C may be raised during a wait."""

_deferring = 0
_requested: int | None = None
"""The signal number of the stop request not yet consumed by the command's top level (SIGTERM outranks SIGINT)."""


def record(signum: int, frame: FrameType | None) -> None:
    """A signal handler that records a stop request (SIGINT or SIGTERM) for ``consume()`` and raises nothing."""
    global _requested
    if _requested != signal.SIGTERM:
        _requested = signum


def interrupt(signum: int, frame: FrameType | None) -> None:
    """The command's SIGINT and SIGTERM handler: records the request, then KeyboardInterrupt now, or as
    ``deferred()`` ends."""
    record(signum, frame)
    if not _deferring:
        raise KeyboardInterrupt


def check() -> None:
    """A safe point of the main thread: KeyboardInterrupt if a stop request is recorded, unless one is already on
    its way up (being handled here) or a ``deferred()`` block holds it back. Elsewhere it does nothing."""
    if (
        _requested is not None
        and not _deferring
        and not isinstance(sys.exc_info()[1], KeyboardInterrupt)
        and threading.current_thread() is threading.main_thread()
    ):
        raise KeyboardInterrupt


def unraisable_hook(unraisable: sys.UnraisableHookArgs) -> None:
    """``sys.unraisablehook`` for the command: the KeyboardInterrupt of a recorded stop request, swallowed where
    CPython ignores exceptions, goes unreported (it is raised again at the next safe point); anything else is
    reported as by default."""
    if _requested is None or not isinstance(unraisable.exc_value, KeyboardInterrupt):
        sys.__unraisablehook__(unraisable)


def consume() -> int | None:
    """The command's top level, once its KeyboardInterrupt has been handled or the command has returned: the
    recorded stop request's signal number (None without one), which is forgotten."""
    global _requested
    signum, _requested = _requested, None
    return signum


@contextmanager
def deferred() -> Iterator[None]:
    """A block of the main thread in which ``interrupt()`` waits for the block's end (nests), a safe point
    (``check()``). Elsewhere (code that also runs on a worker thread, e.g. the anaglyph on the render thread) it
    does nothing: signals only ever reach the main thread."""
    global _deferring
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    _deferring += 1
    try:
        yield
    finally:
        _deferring -= 1
        check()


def as_completed(futures: Iterable[Future]) -> Iterator[Future]:
    """``concurrent.futures.as_completed``, waiting POLL_S at a time inside ``deferred()``."""
    waiting = set(futures)
    while waiting:
        with deferred():
            done, waiting = concurrent.futures.wait(
                waiting, timeout=POLL_S, return_when=concurrent.futures.FIRST_COMPLETED
            )
        yield from done
