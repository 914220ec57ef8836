"""The real landing problem (ALIP + JSBSim twin) through every backend: same outcomes, failures
(infeasible i-loads) stored with the violated condition, nothing lost on the way to the store."""

from __future__ import annotations

import re

import numpy as np
import pytest
from scipy.stats import qmc

from sbo.evaluators import ProcessEvaluator, SerialEvaluator, Task
from sbo.store.store import EvaluationRecord, Store, fingerprint_of

pytestmark = pytest.mark.timeout(600)


@pytest.fixture(scope="module")
def landing():
    from sbo.landing import LandingProblem

    return LandingProblem()


def tasks_for(problem, n: int) -> list[Task]:
    b = np.asarray(problem.bounds)
    u = qmc.Sobol(len(b), seed=1).random(n)
    return [Task(f"k{i:03d}", b[:, 0] + ui * (b[:, 1] - b[:, 0])) for i, ui in enumerate(u)]


def as_dict(pairs):
    return {t.key: (repr(o.y), o.status, o.reason) for t, o in pairs}


def test_landing_outcomes_identical_serial_and_pool_and_stored(landing, tmp_path):
    tasks = tasks_for(landing, 8)  # this Sobol draw holds ok and infeasible points
    serial = as_dict(SerialEvaluator().run(landing, tasks))
    with ProcessEvaluator(2, timeout_s=120) as pool:
        pooled = as_dict(pool.run(landing, tasks))
    assert pooled == serial
    statuses = {v[1] for v in serial.values()}
    assert {"ok", "infeasible"} <= statuses, statuses
    for _y, status, reason in serial.values():
        if status == "infeasible":  # "<condition>: explanation", e.g. "no_junction: ..."
            assert re.match(r"^[a-z_]+: \S", reason), reason
    with Store(tmp_path / "s.sqlite", fingerprint=fingerprint_of(landing)) as store:
        for t, o in SerialEvaluator().run(landing, tasks[:3]):
            store.add(EvaluationRecord.from_outcome(t.key, "default", -1, "initial", 0, t.x, o))
        back = {r.key: (repr(r.outputs), r.status, r.reason) for r in store.records()}
    assert back == {k: serial[k] for k in back}
