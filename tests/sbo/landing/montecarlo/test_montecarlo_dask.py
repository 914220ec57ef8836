"""Monte Carlo on a Dask cluster of separate processes, with a worker killed mid-run."""

from __future__ import annotations

import signal
import sqlite3
import threading
import time
from pathlib import Path

import pytest

from sbo.landing.montecarlo.cli import main


def _kill_when(rows, path: Path, n: int, proc, deadline_s: float = 120.0) -> threading.Thread:
    def watch() -> None:
        t_end = time.time() + deadline_s
        while time.time() < t_end:
            try:
                if len(rows(path)) >= n:
                    proc.send_signal(signal.SIGKILL)
                    return
            except sqlite3.Error:
                pass
            time.sleep(0.05)

    t = threading.Thread(target=watch, daemon=True)
    t.start()
    return t


@pytest.mark.timeout(300)
def test_dask_worker_killed_mid_run_loses_and_repeats_nothing(
    tmp_path, dask_tcp_cluster, store_rows
):
    cluster = dask_tcp_cluster(2)
    serial, dask = tmp_path / "serial", tmp_path / "dask"
    args = ["--n", "20", "--quiet", "--seed", "4"]
    assert main([*args, "--out", str(serial)]) == 0
    victim = cluster.workers[0]
    watcher = _kill_when(store_rows, dask / "store.sqlite", 4, victim)
    assert main([*args, "--out", str(dask), "--dask", cluster.address]) == 0
    watcher.join(timeout=5)
    assert victim.poll() is not None, "the worker was not killed during the run"
    # every flight once, each bit-identical to the serial run, whichever worker flew it
    assert store_rows(dask / "store.sqlite") == store_rows(serial / "store.sqlite")
