"""Segment tasks on a Dask distributed cluster (``comfort analyze --scheduler ADDRESS``; extra ``comfortkit[cluster]``).

Workers read the input by its path (every worker must see the same file at the same path) and return
segment records; nothing is written on a worker. Dask reschedules the tasks of a worker that is lost
(up to its ``distributed.scheduler.allowed-failures``); the client gathers the records and writes the
cache and the outputs, atomically.
"""

from __future__ import annotations

from collections.abc import Callable, Iterator
from typing import TYPE_CHECKING, TypeVar

from comfortkit.errors import UserError

if TYPE_CHECKING:
    from distributed import Client  # the cluster extra, imported when used

CONNECT_TIMEOUT_S = 10.0
"""How long the client waits for the scheduler before saying it cannot be reached."""

T = TypeVar("T")
R = TypeVar("R")


def connect(address: str, timeout_s: float = CONNECT_TIMEOUT_S) -> Client:
    """A ``distributed.Client`` of the scheduler at ``address`` (tcp://host:port), or a UserError saying why not."""
    try:
        from distributed import Client
    except ImportError:
        raise UserError("--scheduler needs Dask distributed: pip install 'comfortkit[cluster]'.") from None
    try:
        return Client(address, timeout=timeout_s, set_as_default=False)
    except (OSError, TimeoutError, ValueError) as error:
        raise UserError(f"Cannot reach the Dask scheduler at '{address}' ({error}).") from None


def run_on_cluster(address: str, task: Callable[[T], R], inputs: list[T]) -> Iterator[R]:
    """``task`` of each input on the cluster; results as they finish (in any order); a UserError once a task's
    workers have died more often than the scheduler retries it."""
    from distributed import KilledWorker, as_completed

    if not inputs:
        return
    with connect(address) as client, client.as_current():
        futures = client.map(task, inputs, pure=False)
        try:
            for future in as_completed(futures):
                yield future.result()
        except KilledWorker:
            raise UserError(
                "The Dask workers running one segment died (killed, out of memory) more often than the scheduler's "
                "distributed.scheduler.allowed-failures allows; rerun once the workers have the memory (the "
                "finished segments are kept in the cache)."
            ) from None
