"""The one error type the CLI turns into a single plain sentence and a non-zero exit, and the
operating-system errors that are the user's environment (a full disk, a read-only folder), not a bug."""

from __future__ import annotations

import errno
from pathlib import Path


class UserError(Exception):
    """Bad input or settings: the message is one sentence saying what is wrong and what to do."""


DISK_FULL = {
    errno.ENOSPC: "the disk is full",
    errno.EDQUOT: "the disk quota is used up",
    errno.EFBIG: "the file is too large for it",
}
NOT_ALLOWED = {
    errno.EROFS: "it is read-only",
    errno.EACCES: "permission is denied",
    errno.EPERM: "permission is denied",
}


def environment_error(error: OSError) -> UserError | None:
    """A full disk, or a read-only or forbidden place, as one sentence; None for any other OSError."""
    if error.errno in DISK_FULL:
        where = f"in '{Path(error.filename).parent}'" if error.filename else "the outputs"
        return UserError(
            f"Cannot write {where}: {DISK_FULL[error.errno]}; free some space or choose another --out or --cache-dir."
        )
    if error.errno in NOT_ALLOWED:
        where = f"'{error.filename}'" if error.filename else "an output or cache folder"
        return UserError(
            f"Cannot use {where}: {NOT_ALLOWED[error.errno]}; choose a place you can write to (--out, --cache-dir)."
        )
    return None
