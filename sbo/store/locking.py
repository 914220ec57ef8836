"""The exclusive per-run lock of a store: an ``flock`` on a side file ``<store>.lock-<run>``.

The kernel releases an ``flock`` when its holder dies, so a run left by ``kill -9`` can be opened
again without manual cleanup. The holder writes who it is (pid, host, time) into the lock file, so
a refused opener can say who holds the run. What the refusal means for a store (which error, which
message) is decided by :class:`sbo.store.store.Store`.
"""

from __future__ import annotations

import contextlib
import errno
import fcntl
import hashlib
import os
import re
import socket
import time
from pathlib import Path

__all__ = ["LockHeldError", "lock_path", "open_lock_file", "release", "take", "write_holder"]


class LockHeldError(Exception):
    """Another open file description holds the lock.

    Attributes
    ----------
    holder : str
        What the holder wrote into the lock file (empty when unreadable).
    """

    def __init__(self, holder: str) -> None:
        super().__init__(holder)
        self.holder = holder


def lock_path(path: Path, run_id: str) -> Path:
    """Side file that locks run ``run_id`` of the store at ``path``."""
    if re.fullmatch(r"[A-Za-z0-9_.-]{1,64}", run_id):
        tag = run_id
    else:
        tag = hashlib.sha1(run_id.encode()).hexdigest()[:16]
    return path.with_name(f"{path.name}.lock-{tag}")


def open_lock_file(lock: Path) -> int:
    """Open (create when missing) the lock file; return its descriptor (raises OSError)."""
    return os.open(lock, os.O_RDWR | os.O_CREAT, 0o644)


def take(fd: int) -> None:
    """Take the exclusive lock on ``fd`` without waiting.

    On failure ``fd`` is closed.

    Raises
    ------
    LockHeldError
        The lock is held elsewhere (chained to the ``OSError`` of ``flock``).
    OSError
        Any other failure of ``flock``.
    """
    try:
        fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except OSError as exc:
        holder = ""
        with contextlib.suppress(OSError, ValueError):
            holder = os.pread(fd, 4096, 0).decode(errors="replace").strip()
        os.close(fd)
        if exc.errno in (errno.EAGAIN, errno.EACCES, errno.EWOULDBLOCK):
            raise LockHeldError(holder) from exc
        raise


def write_holder(fd: int) -> None:
    """Write ``pid <pid> on <host> since <UTC time>`` into the held lock file (raises OSError)."""
    info = (
        f"pid {os.getpid()} on {socket.gethostname()} since "
        f"{time.strftime('%Y-%m-%d %H:%M:%S UTC', time.gmtime())}\n"
    ).encode()
    os.ftruncate(fd, 0)
    os.pwrite(fd, info, 0)


def release(fd: int) -> None:
    """Unlock and close ``fd`` (never raises OSError)."""
    with contextlib.suppress(OSError):
        fcntl.flock(fd, fcntl.LOCK_UN)
    with contextlib.suppress(OSError):
        os.close(fd)
