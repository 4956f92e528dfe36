"""Atomic output: write to a temporary file beside the target, rename only when complete.

Temporaries are named ``.<stem>.<pid>-<random>.part<suffix>``; those of a process that no longer
runs (killed with SIGKILL, say) are removed by the next write of the same target.
"""

from __future__ import annotations

import contextlib
import os
import tempfile
from collections.abc import Iterable, Iterator
from pathlib import Path

from comfortkit.errors import UserError
from comfortkit.runtime.interrupts import check

_UMASK = os.umask(0)
os.umask(_UMASK)


@contextlib.contextmanager
def atomic_path(target: str | Path) -> Iterator[Path]:
    """A temporary path beside ``target`` (same suffix); renamed onto it if the block succeeds.

    On any exception, KeyboardInterrupt included, the temporary file is removed and ``target``
    is left as it was; the rename is a safe point for a stop request (``interrupts.check()``).
    """
    target = Path(target)
    target.parent.mkdir(parents=True, exist_ok=True)
    remove_stale_temporaries(target)
    handle, name = tempfile.mkstemp(
        prefix=f".{target.stem}.{os.getpid()}-", suffix=f".part{target.suffix}", dir=target.parent
    )
    os.close(handle)
    temporary = Path(name)
    try:
        yield temporary
        check()
        os.chmod(temporary, 0o666 & ~_UMASK)  # mkstemp makes 0600; outputs get the usual permissions
        os.replace(temporary, target)
    except BaseException:
        temporary.unlink(missing_ok=True)
        raise


def remove_stale_temporaries(target: str | Path) -> list[Path]:
    """Remove the temporaries of ``target`` left by processes that no longer run; returns them.

    Only names of our own pattern, ``.<stem>.<pid>-*.part<suffix>`` with a dead pid, are touched.
    """
    target = Path(target)
    prefix, suffix = f".{target.stem}.", f".part{target.suffix}"
    names: list[str] = []
    with contextlib.suppress(FileNotFoundError), os.scandir(target.parent) as entries:  # one listing, no pattern
        names = [
            e.name
            for e in entries
            if len(e.name) >= len(prefix) + len(suffix) and e.name.startswith(prefix) and e.name.endswith(suffix)
        ]
    removed: list[Path] = []
    for name in names:
        pid = name[len(prefix) :].split("-", 1)[0]
        if pid.isdigit() and not _running(int(pid)):
            candidate = target.parent / name
            candidate.unlink(missing_ok=True)
            removed.append(candidate)
    return removed


def _running(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True  # someone else's process
    return True


def write_text_atomic(target: str | Path, text: str) -> None:
    with atomic_path(target) as temporary:
        temporary.write_text(text, encoding="utf-8")


def ensure_writable_folder(folder: Path, option: str = "--out") -> None:
    """Create ``folder`` if needed and prove a file can be written there, or say why not (naming ``option``)."""
    if folder.exists() and not folder.is_dir():
        raise UserError(f"The output folder '{folder}' is a file; choose another with {option}.")
    try:
        folder.mkdir(parents=True, exist_ok=True)
        with tempfile.NamedTemporaryFile(dir=folder, prefix=".write-test-"):
            pass
    except OSError as error:
        raise UserError(
            f"Cannot write to the output folder '{folder}' ({error.strerror or error}); choose another with {option}."
        ) from None


def refuse_input_as_output(target: str | Path, inputs: Iterable[str | Path], option: str) -> None:
    """A UserError when ``target`` is one of the ``inputs`` (inputs are never overwritten), naming ``option``."""
    if Path(target).resolve() in {Path(path).resolve() for path in inputs}:
        raise UserError(f"The output '{target}' is an input file; choose another {option}.")
