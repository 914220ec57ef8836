"""Baselines (Sobol search, BoTorch GP, CMA-ES): contract, determinism, storage (the
benchmark's summary numbers: tests/benchmarks/test_curves.py)."""

import math

import numpy as np
import pytest

from sbo.methods.baselines import (
    BASELINES,
    SobolSearch,
    initial_records,
    make_baseline,
    record_loss,
    run_baseline,
    to_unit,
)
from sbo.problems.analytic import FailingRegion, Quadratic
from sbo.search.input_search import sobol
from sbo.store.keys import NOMINAL, baseline_key, initial_key, source_of
from sbo.store.store import EvaluationRecord, Store, fingerprint_of

GP = {"num_restarts": 2, "raw_samples": 64, "maxiter": 30}
FAST = {
    "botorch": GP,
    "botorch-constrained": GP,
    "botorch-composite": {**GP, "mc_samples": 16},
    "sobol": {},
    "cmaes": {},
    "cmaes-resample": {},
}


def make(name: str, d: int, seed: int = 0, **kw):
    if name == "botorch-composite" and "objective" not in kw:
        kw["objective"] = (Quadratic() if d == 2 else FailingRegion()).default_objective()
    return make_baseline(name, d, seed, **{**FAST[name], **kw})


def initial_data(problem, n: int, seed: int = 0, run_id: str = "r"):
    """Records of a loop's initial data: nominal + an n-point Sobol design."""
    obj = problem.default_objective()
    X = np.vstack([problem.nominal[None], sobol(n, problem.bounds, seed)])
    keys = [NOMINAL] + [initial_key(i) for i in range(n)]
    recs = []
    for k, x in zip(keys, X, strict=True):
        out = problem.evaluate(x)
        recs.append(EvaluationRecord.from_outcome(k, run_id, -1, source_of(k), seed, x, out))
    return recs, obj


def drive(baseline, problem, records, budget):
    return run_baseline(problem, problem.default_objective(), baseline, records, budget)


# ---------------------------------------------------------------------------------- contract
@pytest.mark.parametrize("name", sorted(BASELINES))
class TestContract:
    def test_in_bounds_and_records_are_baseline(self, name):
        p = Quadratic()
        recs, _ = initial_data(p, 8)
        out = drive(make(name, 2), p, recs, 6)
        assert [r.key for r in out] == [baseline_key(name, i) for i in range(6)]
        assert all(r.source == "baseline" and r.iteration == i for i, r in enumerate(out))
        X = np.asarray([r.inputs for r in out])
        assert np.all(X >= p.bounds[:, 0]) and np.all(X <= p.bounds[:, 1])

    def test_deterministic_with_the_same_seed(self, name):
        p = Quadratic()
        recs, _ = initial_data(p, 8)
        a = [r.inputs for r in drive(make(name, 2, seed=3), p, recs, 3)]
        b = [r.inputs for r in drive(make(name, 2, seed=3), p, recs, 3)]
        assert a == b

    def test_improves_on_the_initial_best(self, name):
        p = Quadratic()
        recs, obj = initial_data(p, 6, seed=1)
        best0 = min(record_loss(r, obj) for r in recs)
        out = drive(make(name, 2, seed=0), p, recs, 6 if name.startswith("botorch") else 16)
        assert min(record_loss(r, obj) for r in out) < best0

    def test_ask_is_idempotent_and_tell_checks_the_point(self, name):
        b = make(name, 2)
        with pytest.raises(RuntimeError):
            b.ask()
        U, Y = np.array([[0.2, 0.3], [0.7, 0.9], [0.5, 0.1]]), np.array([[1.0], [2.0], [0.5]])
        b.start(U, Y[:, 0], Y)  # (outputs: the quadratic's single output, loss = |y|)
        u = b.ask()
        assert np.array_equal(u, b.ask())
        with pytest.raises(ValueError):
            b.tell(1 - u + 1e-3, 0.1)
        b.tell(u, 0.1, [0.1])
        assert b.iteration == 1

    def test_failures_do_not_stop_it(self, name):
        p = FailingRegion()  # fails where u0 > 0.8
        recs, _ = initial_data(p, 16)
        out = drive(make(name, 13), p, recs, 2)
        assert len(out) == 2


# ---------------------------------------------------------------------------------- specifics
def test_sobol_continues_the_initial_design_sequence():
    p = Quadratic()
    X = sobol(12, p.bounds, 77)
    s = SobolSearch(2, 77, skip=8)
    s.start(to_unit(X[:8], p.bounds), np.ones(8))
    got = []
    for _ in range(4):
        u = s.ask()
        s.tell(u, 1.0)
        got.append(u)
    np.testing.assert_allclose(got, to_unit(X[8:], p.bounds), atol=1e-12)


def test_cmaes_starts_at_the_best_initial_point():
    b = make("cmaes", 2)
    b.start(np.array([[0.2, 0.3], [0.7, 0.9], [0.5, 0.1]]), [1.0, math.inf, 0.5])
    np.testing.assert_array_equal(b.x0, [0.5, 0.1])


def test_gp_failure_policies():
    U, L = np.array([[0.1, 0.1], [0.5, 0.5], [0.9, 0.9]]), [1.0, math.inf, 3.0]
    ex = make("botorch", 2, failure_policy="exclude")
    ex.start(U, L)
    assert len(ex.training_data()[0]) == 2
    pen = make("botorch", 2, failure_policy="penalty")
    pen.start(U, L)
    np.testing.assert_array_equal(pen.training_data()[1], [1.0, 3.0, 3.0])


def test_gp_leaves_global_torch_state_alone():
    import torch

    torch.manual_seed(123)
    before = torch.random.get_rng_state().clone()
    threads = torch.get_num_threads()
    p = Quadratic()
    recs, _ = initial_data(p, 6)
    drive(make("botorch", 2), p, recs, 1)
    assert torch.equal(torch.random.get_rng_state(), before)
    assert torch.get_num_threads() == threads


def test_stored_with_source_baseline_and_resumed_without_resimulating(tmp_path):
    p = Quadratic()
    obj = p.default_objective()
    recs, _ = initial_data(p, 8, run_id="seed0")
    path = tmp_path / "s.sqlite"
    with Store(path, run_id="seed0", fingerprint=fingerprint_of(p)) as store:
        for r in recs:
            store.add(r)
        run_baseline(p, obj, make("cmaes", 2), store.records(), 3, store=store)
        keys = [r.key for r in store.records() if r.source == "baseline" and r.key != NOMINAL]
        assert keys == [baseline_key("cmaes", i) for i in range(3)]

    class Counting(Quadratic):
        calls = 0

        def evaluate(self, x):
            Counting.calls += 1
            return super().evaluate(x)

    with Store(path, run_id="seed0") as store:
        out = run_baseline(Counting(), obj, make("cmaes", 2), store.records(), 5, store=store)
        assert Counting.calls == 2  # three replayed, two new
        assert [r.key for r in out] == [baseline_key("cmaes", i) for i in range(5)]
        assert len(initial_records(store.records())) == 9


def test_replay_with_another_seed_is_refused():
    p = Quadratic()
    recs, obj = initial_data(p, 8)
    done = run_baseline(p, obj, make("cmaes", 2, seed=1), recs, 2)
    with pytest.raises(RuntimeError, match="other inputs"):
        run_baseline(p, obj, make("cmaes", 2, seed=2), recs + done, 2)
