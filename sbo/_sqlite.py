"""The SQLite layout of a store file, and how SQLite failures are worded for the user.

A store file is marked with ``PRAGMA application_id`` (:data:`APPLICATION_ID`) and versioned with
``PRAGMA user_version`` (:data:`SCHEMA_VERSION`); :data:`SCHEMA` creates its tables (idempotent).
"""

from __future__ import annotations

import sqlite3

__all__ = ["APPLICATION_ID", "SCHEMA", "SCHEMA_VERSION", "sqlite_message"]

#: ``PRAGMA application_id`` of every store file
APPLICATION_ID = 0x53424F31  # "SBO1"
#: ``PRAGMA user_version`` this code reads and writes
SCHEMA_VERSION = 1

#: tables of a store file (``runs``, ``meta``, ``evaluations``)
SCHEMA = """
CREATE TABLE IF NOT EXISTS runs (
    run_id      TEXT PRIMARY KEY,
    fingerprint TEXT,
    created_utc REAL NOT NULL,
    opened_utc  REAL NOT NULL
);
CREATE TABLE IF NOT EXISTS meta (
    run_id TEXT NOT NULL REFERENCES runs(run_id),
    key    TEXT NOT NULL,
    value  TEXT NOT NULL,
    PRIMARY KEY (run_id, key)
);
CREATE TABLE IF NOT EXISTS evaluations (
    run_id      TEXT NOT NULL REFERENCES runs(run_id),
    seq         INTEGER NOT NULL,
    key         TEXT NOT NULL,
    iteration   INTEGER NOT NULL,
    source      TEXT NOT NULL,
    seed        INTEGER NOT NULL,
    inputs      TEXT NOT NULL,
    outputs     TEXT,
    status      TEXT NOT NULL,
    reason      TEXT NOT NULL,
    wall_s      REAL NOT NULL,
    created_utc REAL NOT NULL,
    PRIMARY KEY (run_id, seq),
    UNIQUE (run_id, key)
);
"""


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
