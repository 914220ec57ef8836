"""How a store fails: its exception types, and how OS and SQLite failures are worded for the user."""

from __future__ import annotations

import errno
import sqlite3

__all__ = [
    "DuplicateKeyError",
    "IncompatibleStoreError",
    "StoreError",
    "StoreLockedError",
    "os_message",
    "sqlite_message",
]


class StoreError(Exception):
    """The store cannot be opened, read or written (message says why and where)."""


class StoreLockedError(StoreError):
    """Another :class:`~sbo.store.store.Store` object (in this or another process) holds the run."""


class IncompatibleStoreError(StoreError):
    """The run exists with a different fingerprint (message lists the differences)."""


class DuplicateKeyError(StoreError):
    """An evaluation with this key is already stored in the run."""


def os_message(exc: OSError) -> str:
    """What an OS failure means for the user (disk full, not writable, else the error itself)."""
    if exc.errno in (errno.ENOSPC, errno.EDQUOT, errno.EFBIG):
        return f"disk full ({exc.strerror})"
    if exc.errno in (errno.EROFS, errno.EACCES, errno.EPERM):
        return f"not writable ({exc.strerror})"
    return str(exc)


def sqlite_message(exc: sqlite3.Error) -> str:
    """What an SQLite failure means for the user (disk full, read-only, not a store, ...)."""
    text = str(exc)
    low = text.lower()
    name = getattr(exc, "sqlite_errorname", "") or ""
    if "full" in low or name == "SQLITE_FULL":
        return f"disk full ({text})"
    if name in ("SQLITE_IOERR_WRITE", "SQLITE_IOERR_FSYNC", "SQLITE_IOERR_TRUNCATE"):
        return f"write failed: disk full or failing ({text}, {name})"
    if "readonly" in low or "read-only" in low:
        return f"read-only file or directory ({text})"
    if "not a database" in low or "malformed" in low:
        return f"not a valid SQLite store ({text})"
    return text
