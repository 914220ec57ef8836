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

Example
-------
>>> with Store("runs/demo/store.sqlite", run_id="seed0", fingerprint=fp) as store:  # doctest: +SKIP
...     store.add(EvaluationRecord.from_outcome("initial/000000", "seed0", -1, "initial", 0, x, out))
"""

from __future__ import annotations

import contextlib
import csv
import dataclasses
import errno
import fcntl
import hashlib
import json
import math
import os
import re
import shutil
import socket
import sqlite3
import threading
import time
from collections.abc import Iterator, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from sbo.problem import STATUSES, Outcome

__all__ = [
    "SOURCES",
    "DuplicateKeyError",
    "EvaluationRecord",
    "IncompatibleStoreError",
    "Store",
    "StoreError",
    "StoreLockedError",
    "fingerprint_of",
]

#: Where an evaluation came from.
SOURCES: tuple[str, ...] = ("initial", "surrogate", "baseline")

_APPLICATION_ID = 0x53424F31  # "SBO1"
_SCHEMA_VERSION = 1
_DEFAULT_MIN_FREE = 16 * 2**20

_SCHEMA = """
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


class StoreError(Exception):
    """The store cannot be opened, read or written (message says why and where)."""


class StoreLockedError(StoreError):
    """Another :class:`Store` object (in this or another process) holds the run."""


class IncompatibleStoreError(StoreError):
    """The run exists with a different fingerprint (message lists the differences)."""


class DuplicateKeyError(StoreError):
    """An evaluation with this key is already stored in the run."""


# --------------------------------------------------------------------------------------------
# record
# --------------------------------------------------------------------------------------------


def _float_tuple(name: str, values: Any) -> tuple[float, ...]:
    try:
        return tuple(float(v) for v in values)
    except (TypeError, ValueError) as exc:
        raise ValueError(f"EvaluationRecord.{name} must be a sequence of numbers: {exc}") from exc


@dataclass(frozen=True)
class EvaluationRecord:
    """One finished simulation, as stored.

    Attributes
    ----------
    key : str
        Unique within a run, e.g. ``"initial/000017"``, ``"iter/000005"``,
        ``"baseline/<method>/000003"``. Deterministic keys make resume idempotent.
    run_id : str
        Run this record belongs to.
    iteration : int
        Loop iteration (-1 for the initial design).
    source : str
        One of :data:`SOURCES`.
    seed : int
        Seed of the run (or of the baseline repetition).
    inputs : tuple of float, shape (d,)
        Inputs, physical units.
    outputs : tuple of float, shape (n,), or None
        Outputs (``None`` when the simulation produced none).
    status : str
        One of :data:`sbo.problem.STATUSES`.
    reason : str
        Why the status is not ``ok`` (empty otherwise).
    wall_s : float
        Wall-clock time of the simulation, s.
    seq : int
        Insertion order within the run (0, 1, ...), assigned by :meth:`Store.add`; -1 before.
    """

    key: str
    run_id: str
    iteration: int
    source: str
    seed: int
    inputs: tuple[float, ...]
    outputs: tuple[float, ...] | None
    status: str
    reason: str
    wall_s: float
    seq: int = -1

    def __post_init__(self) -> None:
        if not isinstance(self.key, str) or not self.key:
            raise ValueError(f"EvaluationRecord.key must be a non-empty string, got {self.key!r}")
        if not isinstance(self.run_id, str):
            raise ValueError(f"EvaluationRecord.run_id must be a string, got {self.run_id!r}")
        if self.source not in SOURCES:
            raise ValueError(
                f"EvaluationRecord.source must be one of {SOURCES}, got {self.source!r}"
            )
        if self.status not in STATUSES:
            raise ValueError(
                f"EvaluationRecord.status must be one of {STATUSES}, got {self.status!r}"
            )
        object.__setattr__(self, "iteration", int(self.iteration))
        object.__setattr__(self, "seed", int(self.seed))
        object.__setattr__(self, "seq", int(self.seq))
        object.__setattr__(self, "wall_s", float(self.wall_s))
        object.__setattr__(self, "reason", str(self.reason))
        object.__setattr__(self, "inputs", _float_tuple("inputs", self.inputs))
        if self.outputs is not None:
            object.__setattr__(self, "outputs", _float_tuple("outputs", self.outputs))

    @property
    def ok(self) -> bool:
        """True when the outputs can be trusted (status ``ok`` and all finite)."""
        return (
            self.status == "ok"
            and self.outputs is not None
            and all(math.isfinite(v) for v in self.outputs)
        )

    @property
    def outcome(self) -> Outcome:
        """The record as an :class:`~sbo.problem.Outcome`."""
        return Outcome(y=self.outputs, status=self.status, reason=self.reason, wall_s=self.wall_s)

    @classmethod
    def from_outcome(
        cls,
        key: str,
        run_id: str,
        iteration: int,
        source: str,
        seed: int,
        x: Sequence[float],
        outcome: Outcome,
    ) -> EvaluationRecord:
        """Build a record from the inputs and the :class:`~sbo.problem.Outcome` of a simulation."""
        return cls(
            key=key,
            run_id=run_id,
            iteration=iteration,
            source=source,
            seed=seed,
            inputs=tuple(float(v) for v in x),
            outputs=outcome.y,
            status=outcome.status,
            reason=outcome.reason,
            wall_s=outcome.wall_s,
        )


def fingerprint_of(problem: Any, **extra: Any) -> dict[str, Any]:
    """Fingerprint of a :class:`~sbo.problem.Problem` for :class:`Store`.

    Parameters
    ----------
    problem : Problem
        Supplies ``input_names``, ``bounds`` (d, 2) and ``output_names``; its problem id is
        ``problem.problem_id`` when it has one, else the class's qualified name.
    **extra
        Anything else that must match on resume (objective targets, aero scales, ...).

    Returns
    -------
    dict
        JSON-serialisable mapping.
    """
    pid = getattr(problem, "problem_id", None)
    if pid is None:
        cls = type(problem)
        pid = f"{cls.__module__}.{cls.__qualname__}"
    fp: dict[str, Any] = {
        "problem": str(pid),
        "input_names": list(problem.input_names),
        "bounds": [[float(lo), float(hi)] for lo, hi in problem.bounds],
        "output_names": list(problem.output_names),
    }
    fp.update(extra)
    return _jsonable(fp)


# --------------------------------------------------------------------------------------------
# helpers
# --------------------------------------------------------------------------------------------


def _jsonable(value: Any) -> Any:
    """Convert tuples, numpy arrays and scalars to plain JSON types (raises TypeError)."""
    if isinstance(value, Mapping):
        return {str(k): _jsonable(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_jsonable(v) for v in value]
    if hasattr(value, "tolist") and callable(value.tolist):  # numpy array / scalar
        return _jsonable(value.tolist())
    if value is None or isinstance(value, (bool, int, float, str)):
        return value
    raise TypeError(f"not JSON-serialisable: {value!r} ({type(value).__name__})")


def _dumps(value: Any, what: str) -> str:
    try:
        return json.dumps(_jsonable(value), sort_keys=True, allow_nan=False, separators=(",", ":"))
    except (TypeError, ValueError) as exc:
        raise StoreError(f"{what} must be JSON-serialisable and finite: {exc}") from exc


def _diff(stored: Any, given: Any, path: str, out: list[str], labels: Sequence[str]) -> None:
    if isinstance(stored, dict) and isinstance(given, dict):
        for k in sorted(set(stored) | set(given)):
            sub = f"{path}.{k}" if path else k
            if k not in given:
                out.append(f"{sub}: stored {stored[k]!r}, missing in the new configuration")
            elif k not in stored:
                out.append(f"{sub}: not in the stored run, new configuration has {given[k]!r}")
            else:
                names = stored.get("input_names", ()) if k == "bounds" else ()
                _diff(stored[k], given[k], sub, out, names)
        return
    if isinstance(stored, list) and isinstance(given, list) and len(stored) == len(given):
        if stored != given and all(not isinstance(v, (list, dict)) for v in stored + given):
            out.append(f"{path}: stored {stored!r}, new {given!r}")
            return
        for i, (a, b) in enumerate(zip(stored, given, strict=True)):
            label = f"{labels[i]!r}" if i < len(labels) and isinstance(labels[i], str) else str(i)
            _diff(a, b, f"{path}[{label}]", out, ())
        return
    if stored != given:
        out.append(f"{path}: stored {stored!r}, new {given!r}")


def fingerprint_diff(stored: Mapping[str, Any], given: Mapping[str, Any]) -> list[str]:
    """Human-readable differences between two fingerprints (empty when equal)."""
    out: list[str] = []
    _diff(_jsonable(stored), _jsonable(given), "", out, ())
    return out


def _lock_path(path: Path, run_id: str) -> Path:
    if re.fullmatch(r"[A-Za-z0-9_.-]{1,64}", run_id):
        tag = run_id
    else:
        tag = hashlib.sha1(run_id.encode()).hexdigest()[:16]
    return path.with_name(f"{path.name}.lock-{tag}")


def _sqlite_message(exc: sqlite3.Error) -> str:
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


# --------------------------------------------------------------------------------------------
# store
# --------------------------------------------------------------------------------------------


class Store:
    """Durable store of the evaluations of one run (see module docstring).

    Parameters
    ----------
    path : str or Path
        SQLite file; created (with its directory) when missing and ``create`` is true.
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
        self._mutex = threading.RLock()
        self._conn: sqlite3.Connection | None = None
        self._lock_fd: int | None = None
        fp_text = None if fingerprint is None else _dumps(fingerprint, "fingerprint")
        try:
            self._preflight(create, min_free_bytes)
            self._acquire_lock()
            self._open(create, busy_timeout_s, fp_text, overwrite)
        except BaseException:
            self._release()
            raise

    # ----------------------------------------------------------------------------- opening

    def _preflight(self, create: bool, min_free_bytes: int) -> None:
        exists = self.path.exists()
        if not exists and not create:
            raise StoreError(f"no store at {self.path} (nothing to resume)")
        if self.path.is_dir():
            raise StoreError(f"store path {self.path} is a directory, expected a file")
        directory = self.path.parent
        if not exists:
            try:
                directory.mkdir(parents=True, exist_ok=True)
            except OSError as exc:
                raise StoreError(f"cannot create store directory {directory}: {exc}") from exc
        if not os.access(directory, os.W_OK | os.X_OK):
            raise StoreError(f"store directory {directory} is not writable")
        if exists and not os.access(self.path, os.R_OK | os.W_OK):
            raise StoreError(f"store file {self.path} is not readable and writable")
        try:
            free = shutil.disk_usage(directory).free
        except OSError as exc:
            raise StoreError(f"cannot query free space of {directory}: {exc}") from exc
        if free < min_free_bytes:
            raise StoreError(
                f"disk full: only {free / 2**20:.1f} MiB free in {directory}, the store needs at "
                f"least {min_free_bytes / 2**20:.1f} MiB (free space or choose another --out/--store)"
            )

    def _acquire_lock(self) -> None:
        lock = _lock_path(self.path, self.run_id)
        try:
            fd = os.open(lock, os.O_RDWR | os.O_CREAT, 0o644)
        except OSError as exc:
            raise StoreError(f"cannot create lock file {lock}: {exc.strerror or exc}") from exc
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError as exc:
            holder = ""
            with contextlib.suppress(OSError, ValueError):
                holder = os.pread(fd, 4096, 0).decode(errors="replace").strip()
            os.close(fd)
            if exc.errno in (errno.EAGAIN, errno.EACCES, errno.EWOULDBLOCK):
                who = f" (held by {holder})" if holder else ""
                raise StoreLockedError(
                    f"run {self.run_id!r} of store {self.path} is in use by another optimisation"
                    f"{who}; wait for it to finish, or use another --store or run id"
                ) from exc
            raise StoreError(f"cannot lock {lock}: {exc}") from exc
        self._lock_fd = fd
        info = (
            f"pid {os.getpid()} on {socket.gethostname()} since "
            f"{time.strftime('%Y-%m-%d %H:%M:%S UTC', time.gmtime())}\n"
        ).encode()
        try:
            os.ftruncate(fd, 0)
            os.pwrite(fd, info, 0)
        except OSError as exc:
            raise StoreError(f"cannot write lock file {lock}: {_os_message(exc)}") from exc

    def _open(
        self, create: bool, busy_timeout_s: float, fp_text: str | None, overwrite: bool
    ) -> None:
        try:
            conn = sqlite3.connect(
                str(self.path),
                timeout=busy_timeout_s,
                isolation_level=None,
                check_same_thread=False,
            )
        except sqlite3.Error as exc:
            raise StoreError(f"cannot open store {self.path}: {_sqlite_message(exc)}") from exc
        self._conn = conn
        try:
            app_id = conn.execute("PRAGMA application_id").fetchone()[0]
            tables = conn.execute("SELECT count(*) FROM sqlite_master").fetchone()[0]
            if tables and app_id != _APPLICATION_ID:
                raise StoreError(f"{self.path} is an SQLite file but not an sbo store")
            mode = conn.execute("PRAGMA journal_mode=WAL").fetchone()[0]
            if str(mode).lower() != "wal":
                raise StoreError(f"cannot switch {self.path} to WAL journal mode (got {mode!r})")
            conn.execute("PRAGMA synchronous=FULL")
            conn.execute("PRAGMA foreign_keys=ON")
            with self._transaction() as cur:
                if not tables:
                    cur.execute(f"PRAGMA application_id={_APPLICATION_ID}")
                    cur.execute(f"PRAGMA user_version={_SCHEMA_VERSION}")
                for stmt in filter(str.strip, _SCHEMA.split(";")):
                    cur.execute(stmt)
                version = cur.execute("PRAGMA user_version").fetchone()[0]
                if version != _SCHEMA_VERSION:
                    raise StoreError(
                        f"store {self.path} has schema version {version}, this sbo reads "
                        f"version {_SCHEMA_VERSION}"
                    )
                row = cur.execute(
                    "SELECT fingerprint FROM runs WHERE run_id=?", (self.run_id,)
                ).fetchone()
                if row is not None and overwrite:
                    for table in ("evaluations", "meta", "runs"):
                        cur.execute(f"DELETE FROM {table} WHERE run_id=?", (self.run_id,))
                    row = None
                    create = True
                now = time.time()
                if row is None:
                    if not create:
                        runs = [r[0] for r in cur.execute("SELECT run_id FROM runs ORDER BY 1")]
                        raise StoreError(
                            f"store {self.path} has no run {self.run_id!r} to resume "
                            f"(runs: {', '.join(map(repr, runs)) or 'none'})"
                        )
                    cur.execute(
                        "INSERT INTO runs(run_id, fingerprint, created_utc, opened_utc) "
                        "VALUES (?, ?, ?, ?)",
                        (self.run_id, fp_text, now, now),
                    )
                else:
                    stored = row[0]
                    if fp_text is not None and stored is not None and stored != fp_text:
                        diffs = fingerprint_diff(json.loads(stored), json.loads(fp_text))
                        if diffs:  # one line: CLIs often print only the first line
                            shown = "; ".join(diffs[:12])
                            more = f"; ... and {len(diffs) - 12} more" if len(diffs) > 12 else ""
                            raise IncompatibleStoreError(
                                f"run {self.run_id!r} in {self.path} was made with a different "
                                f"configuration: {shown}{more} (use a new --store or run id, or "
                                f"the original configuration)"
                            )
                    if stored is None and fp_text is not None:
                        cur.execute(
                            "UPDATE runs SET fingerprint=? WHERE run_id=?", (fp_text, self.run_id)
                        )
                    cur.execute("UPDATE runs SET opened_utc=? WHERE run_id=?", (now, self.run_id))
        except sqlite3.Error as exc:
            raise StoreError(f"cannot open store {self.path}: {_sqlite_message(exc)}") from exc

    @contextlib.contextmanager
    def _transaction(self) -> Iterator[sqlite3.Cursor]:
        conn = self._require()
        with self._mutex:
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
        text = _dumps(value, f"metadata {key!r}")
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
                f"cannot store evaluation {record.key!r} in {self.path}: {_sqlite_message(exc)}"
            ) from exc
        return dataclasses.replace(record, seq=seq)

    def get(self, key: str) -> EvaluationRecord | None:
        """The record stored under ``key`` in this run, or None."""
        rows = self._query(
            f"SELECT {_COLUMNS} FROM evaluations WHERE run_id=? AND key=?", (self.run_id, key)
        )
        return _row_to_record(rows[0]) if rows else None

    def records(self) -> list[EvaluationRecord]:
        """All records of this run in ``seq`` (insertion) order."""
        rows = self._query(
            f"SELECT {_COLUMNS} FROM evaluations WHERE run_id=? ORDER BY seq", (self.run_id,)
        )
        return [_row_to_record(r) for r in rows]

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

    # ----------------------------------------------------------------------------- export

    def _names(self, kind: str, n: int) -> list[str]:
        fp = self.fingerprint or {}
        names = fp.get(f"{kind}_names")
        if isinstance(names, list) and len(names) == n:
            return [str(v) for v in names]
        return [f"{kind[0]}{i}" for i in range(n)]

    def _table(self) -> tuple[list[str], list[list[Any]]]:
        recs = self.records()
        d = max((len(r.inputs) for r in recs), default=0)
        n = max((len(r.outputs) for r in recs if r.outputs is not None), default=0)
        xs = self._names("input", d)
        ys = self._names("output", n)
        header = [
            "seq",
            "key",
            "run_id",
            "iteration",
            "source",
            "seed",
            "status",
            "reason",
            "wall_s",
        ]
        header += [f"x.{s}" for s in xs] + [f"y.{s}" for s in ys]
        rows = []
        for r in recs:
            out = list(r.outputs) if r.outputs is not None else [None] * n
            row = [
                r.seq,
                r.key,
                r.run_id,
                r.iteration,
                r.source,
                r.seed,
                r.status,
                r.reason,
                r.wall_s,
            ]
            rows.append(row + list(r.inputs) + out)
        return header, rows

    def export_csv(self, path: str | os.PathLike[str]) -> None:
        """Write this run as CSV (one row per record; floats round-trip exactly). Atomic."""
        header, rows = self._table()
        with _atomic_file(Path(path), "w", newline="") as fh:
            writer = csv.writer(fh)
            writer.writerow(header)
            for row in rows:
                writer.writerow(
                    ["" if v is None else (repr(v) if isinstance(v, float) else v) for v in row]
                )

    def export_parquet(self, path: str | os.PathLike[str]) -> None:
        """Write this run as Parquet. Needs the optional dependency ``pyarrow``. Atomic."""
        try:
            import pyarrow as pa
            import pyarrow.parquet as pq
        except ImportError as exc:
            raise StoreError(
                "export_parquet needs the optional dependency pyarrow "
                "(pip install pyarrow); export_csv works without it"
            ) from exc
        header, rows = self._table()
        columns = {h: [row[i] for row in rows] for i, h in enumerate(header)}
        table = pa.table(columns)
        with _atomic_file(Path(path), "wb") as fh:
            pq.write_table(table, fh)

    # ----------------------------------------------------------------------------- plumbing

    def _query(self, sql: str, params: tuple) -> list[tuple]:
        conn = self._require()
        try:
            with self._mutex:
                return conn.execute(sql, params).fetchall()
        except sqlite3.Error as exc:
            raise StoreError(f"cannot read store {self.path}: {_sqlite_message(exc)}") from exc

    def _write(self, sql: str, params: tuple, what: str) -> None:
        try:
            with self._transaction() as cur:
                cur.execute(sql, params)
        except sqlite3.Error as exc:
            raise StoreError(f"cannot store {what} in {self.path}: {_sqlite_message(exc)}") from exc

    def _release(self) -> None:
        if self._conn is not None:
            with contextlib.suppress(sqlite3.Error):
                self._conn.close()
            self._conn = None
        if self._lock_fd is not None:
            with contextlib.suppress(OSError):
                fcntl.flock(self._lock_fd, fcntl.LOCK_UN)
            with contextlib.suppress(OSError):
                os.close(self._lock_fd)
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


_COLUMNS = "key, run_id, iteration, source, seed, inputs, outputs, status, reason, wall_s, seq"


def _row_to_record(row: tuple) -> EvaluationRecord:
    key, run_id, iteration, source, seed, inputs, outputs, status, reason, wall_s, seq = row
    return EvaluationRecord(
        key=key,
        run_id=run_id,
        iteration=iteration,
        source=source,
        seed=seed,
        inputs=tuple(json.loads(inputs)),
        outputs=None if outputs is None else tuple(json.loads(outputs)),
        status=status,
        reason=reason,
        wall_s=wall_s,
        seq=seq,
    )


def _os_message(exc: OSError) -> str:
    if exc.errno in (errno.ENOSPC, errno.EDQUOT, errno.EFBIG):
        return f"disk full ({exc.strerror})"
    if exc.errno in (errno.EROFS, errno.EACCES, errno.EPERM):
        return f"not writable ({exc.strerror})"
    return str(exc)


@contextlib.contextmanager
def _atomic_file(path: Path, mode: str, **kwargs: Any) -> Iterator[Any]:
    """Open a temporary sibling of ``path``; rename it over ``path`` only on success."""
    tmp = path.with_name(f".{path.name}.tmp-{os.getpid()}")
    try:
        with open(tmp, mode, **kwargs) as fh:
            yield fh
            fh.flush()
            os.fsync(fh.fileno())
        os.replace(tmp, path)
    except OSError as exc:
        with contextlib.suppress(OSError):
            tmp.unlink()
        raise StoreError(f"cannot write {path}: {_os_message(exc)}") from exc
    except BaseException:
        with contextlib.suppress(OSError):
            tmp.unlink()
        raise
