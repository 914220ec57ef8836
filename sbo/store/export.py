"""Export the evaluations of one run of a :class:`~sbo.store.store.Store` as CSV or Parquet.

One row per record in ``seq`` order; columns ``seq, key, run_id, iteration, source, seed, status,
reason, wall_s``, then ``x.<input name>`` and ``y.<output name>`` (names from the run's
fingerprint, else ``x0, x1, ...``/``o0, o1, ...``). Files are written atomically: a temporary
sibling is renamed over the target only when complete.

Example
-------
>>> from sbo.store.export import export_csv  # doctest: +SKIP
>>> export_csv(store, "runs/demo/evaluations.csv")  # doctest: +SKIP
"""

from __future__ import annotations

import contextlib
import csv
import os
from collections.abc import Iterator
from pathlib import Path
from typing import Any

from sbo.store.errors import StoreError, os_message
from sbo.store.store import Store

__all__ = ["export_csv", "export_parquet"]


def _names(store: Store, kind: str, n: int) -> list[str]:
    fp = store.fingerprint or {}
    names = fp.get(f"{kind}_names")
    if isinstance(names, list) and len(names) == n:
        return [str(v) for v in names]
    return [f"{kind[0]}{i}" for i in range(n)]


def _table(store: Store) -> tuple[list[str], list[list[Any]]]:
    recs = store.records()
    d = max((len(r.inputs) for r in recs), default=0)
    n = max((len(r.outputs) for r in recs if r.outputs is not None), default=0)
    xs = _names(store, "input", d)
    ys = _names(store, "output", n)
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


def export_csv(store: Store, path: str | os.PathLike[str]) -> None:
    """Write the run of ``store`` as CSV (one row per record; floats round-trip exactly). Atomic.

    Raises
    ------
    StoreError
        The file cannot be written (disk full, not writable, ...); ``path`` is left untouched.
    """
    header, rows = _table(store)
    with _atomic_file(Path(path), "w", newline="") as fh:
        writer = csv.writer(fh)
        writer.writerow(header)
        for row in rows:
            writer.writerow(
                ["" if v is None else (repr(v) if isinstance(v, float) else v) for v in row]
            )


def export_parquet(store: Store, path: str | os.PathLike[str]) -> None:
    """Write the run of ``store`` as Parquet. Needs the optional dependency ``pyarrow``. Atomic.

    Raises
    ------
    StoreError
        ``pyarrow`` is missing, or the file cannot be written; ``path`` is left untouched.
    """
    try:
        import pyarrow as pa
        import pyarrow.parquet as pq
    except ImportError as exc:
        raise StoreError(
            "export_parquet needs the optional dependency pyarrow "
            "(pip install pyarrow); export_csv works without it"
        ) from exc
    header, rows = _table(store)
    columns = {h: [row[i] for row in rows] for i, h in enumerate(header)}
    table = pa.table(columns)
    with _atomic_file(Path(path), "wb") as fh:
        pq.write_table(table, fh)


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
        raise StoreError(f"cannot write {path}: {os_message(exc)}") from exc
    except BaseException:
        with contextlib.suppress(OSError):
            tmp.unlink()
        raise
