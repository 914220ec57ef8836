"""Fixtures shared across the test packages: a Dask cluster of separate processes on loopback."""

from __future__ import annotations

import os
import socket
import subprocess
import sys
import time
from collections.abc import Callable, Iterator
from pathlib import Path

import pytest

from sbo.numerics import pin_kernels

# the product's kernels, as sbo.optimize pins them, before the session's first torch computation:
# a run made in this process then equals the same run made by the command in a subprocess
pin_kernels()

ROOT = Path(__file__).resolve().parents[1]
DASK_CLI = str(Path(sys.executable).with_name("dask"))


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def _wait_for_port(port: int, proc: subprocess.Popen, timeout_s: float) -> None:
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        assert proc.poll() is None, f"dask scheduler exited with code {proc.returncode}"
        with socket.socket() as s:
            if s.connect_ex(("127.0.0.1", port)) == 0:
                return
        time.sleep(0.1)
    raise TimeoutError(f"dask scheduler not listening on port {port} after {timeout_s} s")


def _stop(proc: subprocess.Popen) -> None:
    if proc.poll() is None:
        proc.terminate()
        try:
            proc.wait(timeout=10)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait(timeout=10)


class DaskCluster:
    """A ``dask scheduler`` process and ``dask worker`` processes (``--no-nanny``: one process
    each, so killing one kills that worker), all on 127.0.0.1."""

    def __init__(self, address: str, workers: list[subprocess.Popen]) -> None:
        self.address = address
        self.workers = workers


@pytest.fixture
def dask_tcp_cluster() -> Iterator[Callable[[int], DaskCluster]]:
    """Factory: ``dask_tcp_cluster(n_workers)`` starts the processes; all stop at teardown."""
    procs: list[subprocess.Popen] = []
    env = {
        **os.environ,
        "PYTHONPATH": os.pathsep.join([str(ROOT), os.environ.get("PYTHONPATH", "")]),
        "OMP_NUM_THREADS": "1",
    }
    quiet = {"stdout": subprocess.DEVNULL, "stderr": subprocess.DEVNULL, "cwd": ROOT, "env": env}

    def start(n_workers: int) -> DaskCluster:
        port = _free_port()
        address = f"tcp://127.0.0.1:{port}"
        scheduler = subprocess.Popen(
            [DASK_CLI, "scheduler", "--host", "127.0.0.1", "--port", str(port),
             "--dashboard-address", ":0", "--no-show"],
            **quiet,
        )  # fmt: skip
        procs.append(scheduler)
        _wait_for_port(port, scheduler, 30)
        workers = []
        for _ in range(n_workers):
            w = subprocess.Popen(
                [DASK_CLI, "worker", address, "--nthreads", "1", "--no-nanny", "--no-dashboard"],
                **quiet,
            )
            procs.append(w)
            workers.append(w)
        return DaskCluster(address, workers)

    try:
        yield start
    finally:
        for p in reversed(procs):
            _stop(p)
