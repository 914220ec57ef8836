"""The SQLite layer of a store: location checks, durable connections, schema, transactions.

A store file is marked with ``PRAGMA application_id`` (:data:`APPLICATION_ID`) and versioned with
``PRAGMA user_version`` (:data:`SCHEMA_VERSION`); :data:`SCHEMA` creates its tables (idempotent).
A file store runs in WAL mode with ``synchronous=FULL``, so a committed transaction survives a
``kill -9`` or a power cut. The path :data:`MEMORY` opens a private in-memory database with the
same schema (nothing survives the process; there is nothing to make durable).
"""

from __future__ import annotations

import contextlib
import os
import shutil
import sqlite3
import threading
from collections.abc import Iterator
from pathlib import Path

from sbo.store.errors import StoreError

__all__ = [
    "APPLICATION_ID",
    "MEMORY",
    "SCHEMA",
    "SCHEMA_VERSION",
    "check_location",
    "configure",
    "connect",
    "create_schema",
    "transaction",
]

#: ``PRAGMA application_id`` of every store file
APPLICATION_ID = 0x53424F31  # "SBO1"
#: ``PRAGMA user_version`` this code reads and writes
SCHEMA_VERSION = 1
#: path of an in-memory store (SQLite's own name for it)
MEMORY = ":memory:"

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


def check_location(path: Path, *, create: bool, min_free_bytes: int) -> None:
    """Check, before opening, that a store file can live at ``path`` (creating its directory).

    Raises
    ------
    StoreError
        No file and ``create`` is false, ``path`` is a directory, the directory cannot be created
        or written, the file cannot be read and written, or less than ``min_free_bytes`` are free.
    """
    exists = path.exists()
    if not exists and not create:
        raise StoreError(f"no store at {path} (nothing to resume)")
    if path.is_dir():
        raise StoreError(f"store path {path} is a directory, expected a file")
    directory = path.parent
    if not exists:
        try:
            directory.mkdir(parents=True, exist_ok=True)
        except OSError as exc:
            raise StoreError(f"cannot create store directory {directory}: {exc}") from exc
    if not os.access(directory, os.W_OK | os.X_OK):
        raise StoreError(f"store directory {directory} is not writable")
    if exists and not os.access(path, os.R_OK | os.W_OK):
        raise StoreError(f"store file {path} is not readable and writable")
    try:
        free = shutil.disk_usage(directory).free
    except OSError as exc:
        raise StoreError(f"cannot query free space of {directory}: {exc}") from exc
    if free < min_free_bytes:
        raise StoreError(
            f"disk full: only {free / 2**20:.1f} MiB free in {directory}, the store needs at "
            f"least {min_free_bytes / 2**20:.1f} MiB (free space or choose another --out/--store)"
        )


def connect(path: str | Path, busy_timeout_s: float) -> sqlite3.Connection:
    """Connect in autocommit mode (transactions are explicit), usable from any thread.

    Raises
    ------
    sqlite3.Error
        The file cannot be opened.
    """
    return sqlite3.connect(
        str(path),
        timeout=busy_timeout_s,
        isolation_level=None,
        check_same_thread=False,
    )


def configure(conn: sqlite3.Connection, path: Path, *, in_memory: bool = False) -> bool:
    """Check that ``conn`` is a store or empty and make its writes durable.

    Switches a file to WAL mode with ``synchronous=FULL`` and turns on foreign keys.

    Returns
    -------
    bool
        True when the database is empty (a new store).

    Raises
    ------
    StoreError
        The file is an SQLite file of something else, or cannot be switched to WAL.
    sqlite3.Error
        Any SQLite failure.
    """
    app_id = conn.execute("PRAGMA application_id").fetchone()[0]
    tables = conn.execute("SELECT count(*) FROM sqlite_master").fetchone()[0]
    if tables and app_id != APPLICATION_ID:
        raise StoreError(f"{path} is an SQLite file but not an sbo store")
    if not in_memory:
        mode = conn.execute("PRAGMA journal_mode=WAL").fetchone()[0]
        if str(mode).lower() != "wal":
            raise StoreError(f"cannot switch {path} to WAL journal mode (got {mode!r})")
    conn.execute("PRAGMA synchronous=FULL")
    conn.execute("PRAGMA foreign_keys=ON")
    return not tables


def create_schema(cur: sqlite3.Cursor, path: Path, *, new: bool) -> None:
    """Create the tables (marking a ``new`` store) and check the schema version, in a transaction.

    Raises
    ------
    StoreError
        The store has another schema version than :data:`SCHEMA_VERSION`.
    sqlite3.Error
        Any SQLite failure.
    """
    if new:
        cur.execute(f"PRAGMA application_id={APPLICATION_ID}")
        cur.execute(f"PRAGMA user_version={SCHEMA_VERSION}")
    for stmt in filter(str.strip, SCHEMA.split(";")):
        cur.execute(stmt)
    version = cur.execute("PRAGMA user_version").fetchone()[0]
    if version != SCHEMA_VERSION:
        raise StoreError(
            f"store {path} has schema version {version}, this sbo reads version {SCHEMA_VERSION}"
        )


@contextlib.contextmanager
def transaction(conn: sqlite3.Connection, mutex: threading.RLock) -> Iterator[sqlite3.Cursor]:
    """``BEGIN IMMEDIATE`` ... ``COMMIT`` under ``mutex``; rolled back on any exception."""
    with mutex:
        cur = conn.cursor()
        cur.execute("BEGIN IMMEDIATE")
        try:
            yield cur
        except BaseException:
            with contextlib.suppress(sqlite3.Error):
                cur.execute("ROLLBACK")
            raise
        else:
            try:
                cur.execute("COMMIT")
            except BaseException:
                with contextlib.suppress(sqlite3.Error):
                    cur.execute("ROLLBACK")
                raise
        finally:
            cur.close()
