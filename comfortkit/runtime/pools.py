"""Process pools that stop when they are left early.

``concurrent.futures.ProcessPoolExecutor`` used as a context manager runs every task already
submitted before it lets an exception through, so Ctrl-C, SIGTERM or a failed task would wait for
a whole film's segments or every remaining shot sheet. ``process_pool`` cancels the tasks not yet
begun instead (the running ones finish: a process is not killed mid-write).
"""

from __future__ import annotations

import multiprocessing
from collections.abc import Iterator
from concurrent.futures import ProcessPoolExecutor
from contextlib import contextmanager
from typing import Any


def warm_forkserver(modules: list[str]) -> None:
    """Start the forkserver now, on a thread of its own, with ``modules`` imported in it: the pool processes made
    later fork from it with those modules loaded, so their imports (matplotlib's for the shot sheets: 1.5-2 s a
    process) overlap the work before the pool rather than delay it. A no-op once the server runs."""
    import threading
    from multiprocessing import forkserver

    multiprocessing.set_forkserver_preload(modules)
    threading.Thread(target=forkserver.ensure_running, name="comfortkit-forkserver", daemon=True).start()


@contextmanager
def process_pool(workers: int, **options: Any) -> Iterator[ProcessPoolExecutor]:
    """A pool of ``workers`` forkserver processes (none of this process's threads are copied); ``options`` go to
    ProcessPoolExecutor (e.g. initializer). Left by an exception, or closed inside a generator, it cancels what
    has not begun."""
    pool = ProcessPoolExecutor(workers, mp_context=multiprocessing.get_context("forkserver"), **options)
    try:
        yield pool
    except BaseException:
        pool.shutdown(wait=True, cancel_futures=True)
        raise
    pool.shutdown()
