"""The ``runs`` table of a store: creating, overwriting and re-opening a run with its fingerprint.

A run's fingerprint is fixed when the run is created. Re-opening the run with another fingerprint
raises :class:`~sbo.store.errors.IncompatibleStoreError` naming every difference, so ``--resume``
never mixes evaluations of two configurations.
"""

from __future__ import annotations

import json
import sqlite3
import time
from pathlib import Path

from sbo.store.errors import IncompatibleStoreError, StoreError
from sbo.store.fingerprint import fingerprint_diff

__all__ = ["open_run"]

#: differences listed in an :class:`IncompatibleStoreError` before "... and N more"
_SHOWN_DIFFS = 12


def open_run(
    cur: sqlite3.Cursor,
    path: Path,
    run_id: str,
    fp_text: str | None,
    *,
    create: bool,
    overwrite: bool,
) -> None:
    """Create or re-open run ``run_id`` inside the transaction of ``cur``.

    Parameters
    ----------
    cur : sqlite3.Cursor
        Cursor of an open write transaction.
    path : Path
        The store (for messages).
    run_id : str
        The run.
    fp_text : str, optional
        Canonical JSON of the fingerprint (:func:`sbo.store.fingerprint.canonical_json`). Stored with a
        new run, or with an existing run that has none; otherwise compared with the stored one.
    create : bool
        Create the run when missing (else :class:`StoreError`).
    overwrite : bool
        Delete the run's evaluations, metadata and fingerprint first, then create it anew.

    Raises
    ------
    StoreError
        The run is missing and ``create`` is false.
    IncompatibleStoreError
        The run has another fingerprint.
    sqlite3.Error
        Any SQLite failure.
    """
    row = cur.execute("SELECT fingerprint FROM runs WHERE run_id=?", (run_id,)).fetchone()
    if row is not None and overwrite:
        for table in ("evaluations", "meta", "runs"):
            cur.execute(f"DELETE FROM {table} WHERE run_id=?", (run_id,))
        row = None
        create = True
    now = time.time()
    if row is None:
        if not create:
            runs = [r[0] for r in cur.execute("SELECT run_id FROM runs ORDER BY 1")]
            raise StoreError(
                f"store {path} has no run {run_id!r} to resume "
                f"(runs: {', '.join(map(repr, runs)) or 'none'})"
            )
        cur.execute(
            "INSERT INTO runs(run_id, fingerprint, created_utc, opened_utc) VALUES (?, ?, ?, ?)",
            (run_id, fp_text, now, now),
        )
        return
    stored = row[0]
    if fp_text is not None and stored is not None and stored != fp_text:
        _check_compatible(path, run_id, stored, fp_text)
    if stored is None and fp_text is not None:
        cur.execute("UPDATE runs SET fingerprint=? WHERE run_id=?", (fp_text, run_id))
    cur.execute("UPDATE runs SET opened_utc=? WHERE run_id=?", (now, run_id))


def _check_compatible(path: Path, run_id: str, stored: str, given: str) -> None:
    """Raise :class:`IncompatibleStoreError` when the two fingerprint texts differ in content."""
    diffs = fingerprint_diff(json.loads(stored), json.loads(given))
    if diffs:  # one line: CLIs often print only the first line
        shown = "; ".join(diffs[:_SHOWN_DIFFS])
        n_more = len(diffs) - _SHOWN_DIFFS
        more = f"; ... and {n_more} more" if n_more > 0 else ""
        raise IncompatibleStoreError(
            f"run {run_id!r} in {path} was made with a different configuration: {shown}{more} "
            f"(use a new --store or run id, or the original configuration)"
        )
