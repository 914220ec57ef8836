"""Helpers of the landing kill -9 / resume tests: rows of a store, results without wall times."""

from __future__ import annotations

import sqlite3
from pathlib import Path
from typing import Any


def count_rows(path: Path, where: str) -> int:
    """Evaluations of the store at ``path`` matching the SQL ``where`` (0 while it is absent,
    locked or half-written: the tests poll it while a run writes)."""
    if not path.exists():
        return 0
    try:
        con = sqlite3.connect(f"file:{path}?mode=ro", uri=True, timeout=30)
    except sqlite3.Error:
        return 0
    try:
        return con.execute(f"select count(*) from evaluations where {where}").fetchone()[0]
    except sqlite3.Error:
        return 0
    finally:
        con.close()


def strip_times(d: Any) -> Any:
    """``d`` without the keys ending in ``_s`` (wall times), at every depth."""
    if isinstance(d, dict):
        return {k: strip_times(v) for k, v in d.items() if not k.endswith("_s")}
    if isinstance(d, list):
        return [strip_times(v) for v in d]
    return d
