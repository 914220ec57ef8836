"""Shared by the Monte Carlo tests: the stored flights of a run, read straight from SQLite."""

from __future__ import annotations

import sqlite3
from collections.abc import Callable
from pathlib import Path

import pytest


def _store_rows(path: Path) -> list[tuple]:
    con = sqlite3.connect(f"file:{path}?mode=ro", uri=True)
    try:
        return con.execute(
            "select key, status, reason, inputs, outputs from evaluations order by key"
        ).fetchall()
    finally:
        con.close()


@pytest.fixture
def store_rows() -> Callable[[Path], list[tuple]]:
    """``store_rows(path)``: (key, status, reason, inputs, outputs) of every stored flight."""
    return _store_rows
