"""Open a run's store for a command, or refuse in one line: :func:`open_store`.

Every command that writes a store (``python -m sbo.optimize``, its robust run's member store,
``python -m sbo.montecarlo``) opens it here: a new run needs a store without records of its run
(``--overwrite`` clears them), ``--resume`` needs the store to exist, and a store the run cannot
open (another process holds it, another configuration, not a database, no space) is refused with
the first line of the store's own message, as a :class:`~sbo.config.ConfigError`.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

from cli_common import error_line
from sbo.config import ConfigError
from sbo.store.errors import StoreError
from sbo.store.store import Store

__all__ = ["open_store"]


def open_store(
    path: Path,
    *,
    run_id: str,
    fingerprint: dict[str, Any],
    resume: bool,
    overwrite: bool = False,
    holds: str = "evaluations",
    instead: str = "--overwrite to start over",
    create: bool | None = None,
) -> Store:
    """Open the run's store, or refuse with one line.

    A new run (``resume`` false) needs a store without records of ``run_id`` (``overwrite``
    clears them, under the run's lock); ``resume`` needs the store to exist. A store the run
    cannot open (locked by another process, another configuration, not a database, no space)
    is refused with the first line of the store's own message.

    Parameters
    ----------
    path : Path
        The SQLite file.
    run_id, fingerprint
        The run inside it, and what must match on resume (:class:`sbo.store.store.Store`).
    resume, overwrite : bool
        The command's ``--resume`` and ``--overwrite``.
    holds : str
        What the records are, in the refusal of a non-empty store (``"flights"``).
    instead : str
        The alternative to ``--resume`` that refusal offers (``"use another --out"``).
    create : bool, optional
        Create the run when it is missing (default: only without ``resume``; a member run is
        created on resume too, its first member may not have been stored yet).

    Raises
    ------
    ConfigError
        The store is refused.
    """
    if resume and not Path(path).exists():
        raise ConfigError(f"--resume: store {path} does not exist")
    create = not resume if create is None else create
    try:
        store = Store(
            path, run_id=run_id, fingerprint=fingerprint, create=create, overwrite=overwrite
        )
    except StoreError as exc:
        raise ConfigError(error_line(exc)) from None
    if not resume and len(store) > 0:
        n = len(store)
        store.close()
        raise ConfigError(
            f"store {path} already holds {n} {holds}; pass --resume to continue it or {instead}"
        )
    return store
