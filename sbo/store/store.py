"""Durable, crash-safe storage of every finished simulation (SQLite, WAL).

One store file holds any number of *runs* (``run_id``). Each run has

* a **fingerprint** (input names, bounds, output names, problem id, ...) fixed when the run is
  created: re-opening the run with a different fingerprint raises :class:`IncompatibleStoreError`
  naming every difference, so ``--resume`` never mixes evaluations of two configurations;
* **metadata** (``put_meta``/``get_meta``, JSON values);
* **evaluations**: one row per finished simulation, committed durably (``synchronous=FULL``)
  before :meth:`Store.add` returns. A ``kill -9`` at any moment loses at most the evaluation that
  was running; nothing stored is ever lost or half-written.

Concurrency: a :class:`Store` object holds an exclusive lock on ``(path, run_id)`` for its whole
life (an ``flock`` on a side file ``<path>.lock-<run>``). A second opener of the same run, in this
or another process, gets :class:`StoreLockedError` saying who holds it. The kernel releases the
lock when the holder dies, so a run left by ``kill -9`` resumes without manual cleanup. Different
runs may share one store file at the same time (SQLite serialises their writes).

``Store(MEMORY)`` (``":memory:"``) is the same store in a private in-memory SQLite database: same
interface and semantics (keys, ``seq``, JSON metadata, fingerprint checks), but no file, no lock
and nothing kept after it is closed. :class:`sbo.Loop` uses one when it is given no store.

Layout: the exceptions are in :mod:`sbo.store.errors`, the SQLite file layout, connection and
transactions in :mod:`sbo.store.sqlite`, the ``runs`` table in :mod:`sbo.store.runs`, the run lock in
:mod:`sbo.store.locking`, the record type in :mod:`sbo.store.records`, CSV/Parquet export in
:mod:`sbo.store.export`.

Example
-------
>>> with Store("runs/demo/store.sqlite", run_id="seed0", fingerprint=fp) as store:  # doctest: +SKIP
...     store.add(EvaluationRecord.from_outcome("initial/000000", "seed0", -1, "initial", 0, x, out))
"""

from __future__ import annotations

import contextlib
import dataclasses
import hashlib
import json
import os
import sqlite3
import threading
import time
from collections.abc import Iterator
from pathlib import Path
from typing import Any

from sbo.store import locking as _locking
from sbo.store import sqlite as _sqlite
from sbo.store.errors import (
    DuplicateKeyError,
    IncompatibleStoreError,
    StoreError,
    StoreLockedError,
    os_message,
    sqlite_message,
)
from sbo.store.fingerprint import canonical_json, fingerprint_diff, fingerprint_of
from sbo.store.keys import SOURCES
from sbo.store.records import COLUMNS, EvaluationRecord, row_to_record
from sbo.store.runs import open_run

__all__ = [
    "MEMORY",
    "SOURCES",
    "DuplicateKeyError",
    "EvaluationRecord",
    "IncompatibleStoreError",
    "Store",
    "StoreError",
    "StoreLockedError",
    "fingerprint_diff",
    "fingerprint_of",
]

#: path of an in-memory store (``Store(MEMORY)``): same interface, nothing kept on disk
MEMORY = _sqlite.MEMORY

_DEFAULT_MIN_FREE = 16 * 2**20


class Store:
    """Durable store of the evaluations of one run (see module docstring).

    Parameters
    ----------
    path : str or Path
        SQLite file; created (with its directory) when missing and ``create`` is true.
        :data:`MEMORY` (``":memory:"``): a private in-memory store (no file, no lock).
    run_id : str
        Run inside the file.
    fingerprint : dict, optional
        Configuration identity (see :func:`fingerprint_of`). Stored when the run is created;
        compared on every later open (:class:`IncompatibleStoreError` on any difference).
    create : bool
        Create the file and the run when missing; if false they must exist (``--resume``).
    min_free_bytes : int
        Refuse to open (``StoreError``) when the directory has less free space than this.
    busy_timeout_s : float
        How long a write waits for another run's writer on the same file.
    overwrite : bool
        Delete this run's evaluations, metadata and fingerprint first (``--overwrite``). Done
        under the run lock, so a run still in progress elsewhere is refused, never erased.

    Raises
    ------
    StoreError
        Unwritable directory, disk (nearly) full, not a store, missing run with ``create=False``.
    StoreLockedError
        The run is open elsewhere.
    IncompatibleStoreError
        The run exists with a different fingerprint.
    """

    def __init__(
        self,
        path: str | os.PathLike[str],
        *,
        run_id: str = "default",
        fingerprint: dict | None = None,
        create: bool = True,
        min_free_bytes: int = _DEFAULT_MIN_FREE,
        busy_timeout_s: float = 30.0,
        overwrite: bool = False,
    ) -> None:
        if not isinstance(run_id, str) or not run_id:
            raise StoreError(f"run_id must be a non-empty string, got {run_id!r}")
        self.path = Path(path)
        self.run_id = run_id
        self.in_memory = str(path) == MEMORY
        self._mutex = threading.RLock()
        self._conn: sqlite3.Connection | None = None
        self._lock_fd: int | None = None
        fp_text = None if fingerprint is None else canonical_json(fingerprint, "fingerprint")
        try:
            if not self.in_memory:  # a private in-memory database needs no file, space or lock
                _sqlite.check_location(self.path, create=create, min_free_bytes=min_free_bytes)
                self._acquire_lock()
            self._open(create, busy_timeout_s, fp_text, overwrite)
        except BaseException:
            self._release()
            raise

    # ----------------------------------------------------------------------------- opening

    def _acquire_lock(self) -> None:
        lock = _locking.lock_path(self.path, self.run_id)
        try:
            fd = _locking.open_lock_file(lock)
        except OSError as exc:
            raise StoreError(f"cannot create lock file {lock}: {exc.strerror or exc}") from exc
        try:
            _locking.take(fd)
        except _locking.LockHeldError as held:
            who = f" (held by {held.holder})" if held.holder else ""
            raise StoreLockedError(
                f"run {self.run_id!r} of store {self.path} is in use by another optimisation"
                f"{who}; wait for it to finish, or use another --store or run id"
            ) from held.__cause__
        except OSError as exc:
            raise StoreError(f"cannot lock {lock}: {exc}") from exc
        self._lock_fd = fd
        try:
            _locking.write_holder(fd)
        except OSError as exc:
            raise StoreError(f"cannot write lock file {lock}: {os_message(exc)}") from exc

    def _open(
        self, create: bool, busy_timeout_s: float, fp_text: str | None, overwrite: bool
    ) -> None:
        try:
            self._conn = _sqlite.connect(MEMORY if self.in_memory else self.path, busy_timeout_s)
        except sqlite3.Error as exc:
            raise StoreError(f"cannot open store {self.path}: {sqlite_message(exc)}") from exc
        try:
            new = _sqlite.configure(self._conn, self.path, in_memory=self.in_memory)
            with self._transaction() as cur:
                _sqlite.create_schema(cur, self.path, new=new)
                open_run(cur, self.path, self.run_id, fp_text, create=create, overwrite=overwrite)
        except sqlite3.Error as exc:
            raise StoreError(f"cannot open store {self.path}: {sqlite_message(exc)}") from exc

    @contextlib.contextmanager
    def _transaction(self) -> Iterator[sqlite3.Cursor]:
        with _sqlite.transaction(self._require(), self._mutex) as cur:
            yield cur

    def _require(self) -> sqlite3.Connection:
        if self._conn is None:
            raise StoreError(f"store {self.path} is closed")
        return self._conn

    # ----------------------------------------------------------------------------- public

    @property
    def fingerprint(self) -> dict | None:
        """The fingerprint stored with this run (None if it was created without one)."""
        row = self._query("SELECT fingerprint FROM runs WHERE run_id=?", (self.run_id,))
        return None if not row or row[0][0] is None else json.loads(row[0][0])

    def put_meta(self, key: str, value: Any) -> None:
        """Store a JSON-serialisable ``value`` under ``key`` for this run (overwrites)."""
        text = canonical_json(value, f"metadata {key!r}")
        self._write(
            "INSERT INTO meta(run_id, key, value) VALUES (?, ?, ?) "
            "ON CONFLICT(run_id, key) DO UPDATE SET value=excluded.value",
            (self.run_id, str(key), text),
            what=f"metadata {key!r}",
        )

    def get_meta(self, key: str, default: Any = None) -> Any:
        """The value stored under ``key`` for this run, or ``default``."""
        rows = self._query("SELECT value FROM meta WHERE run_id=? AND key=?", (self.run_id, key))
        return default if not rows else json.loads(rows[0][0])

    def add(self, record: EvaluationRecord) -> EvaluationRecord:
        """Store ``record`` durably and return it with its ``seq``.

        Raises
        ------
        DuplicateKeyError
            The key is already stored in this run (the stored record is left untouched).
        StoreError
            Wrong run id, disk full or I/O error (the store stays consistent; nothing partial).
        """
        if not isinstance(record, EvaluationRecord):
            raise TypeError(f"Store.add expects an EvaluationRecord, got {type(record).__name__}")
        if record.run_id != self.run_id:
            raise StoreError(
                f"record {record.key!r} belongs to run {record.run_id!r}, this store is open "
                f"on run {self.run_id!r}"
            )
        inputs = json.dumps(record.inputs, allow_nan=True)
        outputs = None if record.outputs is None else json.dumps(record.outputs, allow_nan=True)
        try:
            with self._transaction() as cur:
                dup = cur.execute(
                    "SELECT seq FROM evaluations WHERE run_id=? AND key=?",
                    (self.run_id, record.key),
                ).fetchone()
                if dup is not None:
                    raise DuplicateKeyError(
                        f"evaluation {record.key!r} is already stored in run {self.run_id!r} "
                        f"(seq {dup[0]}) of {self.path}"
                    )
                seq = cur.execute(
                    "SELECT COALESCE(MAX(seq), -1) + 1 FROM evaluations WHERE run_id=?",
                    (self.run_id,),
                ).fetchone()[0]
                cur.execute(
                    "INSERT INTO evaluations(run_id, seq, key, iteration, source, seed, inputs, "
                    "outputs, status, reason, wall_s, created_utc) "
                    "VALUES (?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?)",
                    (
                        self.run_id,
                        seq,
                        record.key,
                        record.iteration,
                        record.source,
                        record.seed,
                        inputs,
                        outputs,
                        record.status,
                        record.reason,
                        record.wall_s,
                        time.time(),
                    ),
                )
        except sqlite3.Error as exc:
            raise StoreError(
                f"cannot store evaluation {record.key!r} in {self.path}: {sqlite_message(exc)}"
            ) from exc
        return dataclasses.replace(record, seq=seq)

    def get(self, key: str) -> EvaluationRecord | None:
        """The record stored under ``key`` in this run, or None."""
        rows = self._query(
            f"SELECT {COLUMNS} FROM evaluations WHERE run_id=? AND key=?", (self.run_id, key)
        )
        return row_to_record(rows[0]) if rows else None

    def records(self) -> list[EvaluationRecord]:
        """All records of this run in ``seq`` (insertion) order."""
        rows = self._query(
            f"SELECT {COLUMNS} FROM evaluations WHERE run_id=? ORDER BY seq", (self.run_id,)
        )
        return [row_to_record(r) for r in rows]

    def __len__(self) -> int:
        return int(
            self._query("SELECT count(*) FROM evaluations WHERE run_id=?", (self.run_id,))[0][0]
        )

    def __contains__(self, key: object) -> bool:
        return isinstance(key, str) and self.get(key) is not None

    def runs(self) -> list[str]:
        """Every run id in the file."""
        return [r[0] for r in self._query("SELECT run_id FROM runs ORDER BY run_id", ())]

    def digest(self) -> str:
        """SHA-256 of this run's records in key order, ignoring ``seq`` and wall times.

        Equal for runs with bit-identical evaluations, whatever the order in which parallel
        workers finished them.
        """
        h = hashlib.sha256()
        for r in sorted(self.records(), key=lambda rec: rec.key):
            h.update(
                repr(
                    (
                        r.key,
                        r.iteration,
                        r.source,
                        r.seed,
                        r.inputs,
                        r.outputs,
                        r.status,
                        r.reason,
                    )
                ).encode()
            )
        return h.hexdigest()

    # ----------------------------------------------------------------------------- plumbing

    def _query(self, sql: str, params: tuple) -> list[tuple]:
        conn = self._require()
        try:
            with self._mutex:
                return conn.execute(sql, params).fetchall()
        except sqlite3.Error as exc:
            raise StoreError(f"cannot read store {self.path}: {sqlite_message(exc)}") from exc

    def _write(self, sql: str, params: tuple, what: str) -> None:
        try:
            with self._transaction() as cur:
                cur.execute(sql, params)
        except sqlite3.Error as exc:
            raise StoreError(f"cannot store {what} in {self.path}: {sqlite_message(exc)}") from exc

    def _release(self) -> None:
        if self._conn is not None:
            with contextlib.suppress(sqlite3.Error):
                self._conn.close()
            self._conn = None
        if self._lock_fd is not None:
            _locking.release(self._lock_fd)
            self._lock_fd = None

    @property
    def closed(self) -> bool:
        """True after :meth:`close`."""
        return self._conn is None

    def close(self) -> None:
        """Close the database and release the run lock (idempotent)."""
        with self._mutex:
            self._release()

    def __enter__(self) -> Store:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def __del__(self) -> None:  # pragma: no cover - best effort
        with contextlib.suppress(Exception):
            self._release()

    def __repr__(self) -> str:
        state = "closed" if self.closed else "open"
        return f"Store({str(self.path)!r}, run_id={self.run_id!r}, {state})"
