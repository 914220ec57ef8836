"""Memory stays flat over 1,000 consecutive digital-twin flights in one process (slow)."""

from __future__ import annotations

import json
import sys

import pytest
from clirun import ROOT, run

pytestmark = [pytest.mark.slow, pytest.mark.timeout(3600)]


def test_rss_flat_over_1000_twin_flights_slow():
    res = run(
        [sys.executable, str(ROOT / "benchmarks" / "bench_memory.py"), "--json"], timeout=3500
    )
    assert res.returncode == 0, res.stderr[-3000:]
    out = json.loads(res.stdout)
    assert out["flights"] == 1000
    assert sum(out["statuses"].values()) == 1000
    assert out["growth_after_warmup_mib"] < 16.0, out
    assert out["slope_kib_per_flight"] < 8.0, out
