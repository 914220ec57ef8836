"""The loop on analytic problems: optimum found, stopping criteria, failures, ask/tell, resume."""

import math

import numpy as np
import pytest

from sbo.config import LoopConfig, SearchConfig, StopConfig, TrainConfig, TuningConfig
from sbo.evaluators import SerialEvaluator, Task
from sbo.landing.standin import FailingRegion, LandingLike, NaNRegion
from sbo.methods.surrogate import Loop
from sbo.models.surrogate import HyperParams
from sbo.problems.analytic import Quadratic
from sbo.problems.protocol import Outcome
from sbo.result import Result
from sbo.seeds import derive_seed
from sbo.store.keys import ITERATION_PREFIX, NOMINAL, baseline_key, initial_key, iteration_key
from sbo.store.store import MEMORY, Store, fingerprint_of


def fast(**kw) -> LoopConfig:
    base = dict(
        n_initial=48,
        max_iterations=6,
        seed=0,
        hyper=HyperParams(n_layers=2, width=32, lr=1e-2, batch_size=32),
        train=TrainConfig(max_epochs=120, patience=15),
        tuning=TuningConfig(n_trials=0),
        search=SearchConfig(starts=32, steps=150, lr=0.01),
        stop=StopConfig(tolerances=None, patience=0, repeat_tol=0.0),
    )
    base.update(kw)
    return LoopConfig(**base)


def run(problem, config, store=None, **kw) -> Result:
    return Loop(problem, config=config, store=store, evaluator=SerialEvaluator(), **kw).run()


def test_finds_quadratic_optimum():
    p = Quadratic()
    cfg = fast(n_initial=32, max_iterations=12, stop=StopConfig(tolerances={"y": 1e-3}))
    res = run(p, cfg)
    assert res.stop_reason == "goal"
    assert res.best.loss <= 1e-3
    x = np.array(list(res.best.inputs.values()))
    np.testing.assert_allclose(x, p.optimum, atol=0.04)
    assert res.best.key.startswith(ITERATION_PREFIX)  # found by the surrogate, not the design


def test_finds_landing_like_optimum_13d():
    p = LandingLike()
    cfg = fast(
        n_initial=200,
        max_iterations=12,
        hyper=HyperParams(n_layers=2, width=64, lr=5e-3, batch_size=32),
        train=TrainConfig(max_epochs=200, patience=25),
        search=SearchConfig(starts=64, steps=250, lr=0.01),
        stop=StopConfig(tolerances={"sink_rate_fps": 0.05, "horizontal_velocity_kt": 0.5}),
    )
    res = run(p, cfg)
    init_best = res.extra["initial_best_loss"]
    assert res.nominal.loss > 0.5
    assert res.best.loss < 0.1  # the optimum is 0
    assert res.best.loss < 0.5 * init_best  # the surrogate iterations did the work
    assert res.best.key.startswith(ITERATION_PREFIX)


def test_stop_max_iterations():
    res = run(Quadratic(), fast(n_initial=16, max_iterations=3))
    assert res.stop_reason == "max_iterations" and res.iterations == 3
    assert res.n_evaluations == 1 + 16 + 3 and len(res.history) == 3


def test_stop_goal_before_any_iteration():
    res = run(Quadratic(), fast(n_initial=16, stop=StopConfig(tolerances={"y": 10.0})))
    assert res.stop_reason == "goal" and res.iterations == 0


def test_stop_no_improvement():
    stop = StopConfig(patience=2, min_improvement=1e9)
    res = run(Quadratic(), fast(n_initial=16, max_iterations=10, stop=stop))
    assert res.stop_reason == "converged: no improvement in 2 iterations"
    assert res.iterations == 2


def test_stop_proposal_repeats():
    stop = StopConfig(patience=0, repeat_tol=1.0)  # every proposal is within 1 box of the last
    res = run(Quadratic(), fast(n_initial=16, max_iterations=10, stop=stop))
    assert res.stop_reason == "converged: proposal repeats"
    assert res.iterations == 1


class AlwaysFails(Quadratic):
    failure_statuses = ("crashed",)

    def evaluate(self, x):
        return Outcome.failure("crashed", "always")


def test_stop_no_data_when_everything_fails():
    res = run(AlwaysFails(), fast(n_initial=8))
    assert res.stop_reason.startswith("no_data") and res.best is None
    assert res.n_failed == 9 and res.nominal.status == "crashed" and math.isinf(res.nominal.loss)


@pytest.mark.parametrize("policy", ["exclude", "penalty", "classifier"])
def test_failures_are_stored_and_skipped(tmp_path, policy):
    p = FailingRegion()
    with Store(tmp_path / "s.sqlite", fingerprint=fingerprint_of(p)) as store:
        loop = Loop(
            p,
            config=fast(n_initial=64, max_iterations=4, failure_policy=policy),
            store=store,
            evaluator=SerialEvaluator(),
        )
        res = loop.run()
        recs = store.records()
        failed = [r for r in recs if r.status == "crashed"]
        assert failed and all(r.outputs is None and "failing region" in r.reason for r in failed)
        assert len(recs) == res.n_evaluations == 1 + 64 + 4
        X, Y = loop.dataset()
        n_ok = sum(r.ok for r in recs if r.source != "baseline")
        assert len(X) == (len(recs) - 1 if policy == "penalty" else n_ok)
        assert np.all(np.isfinite(Y))
    assert res.stop_reason == "max_iterations" and res.best.status == "ok"


def test_nan_outputs_become_diverged():
    p = NaNRegion()
    loop = Loop(p, config=fast(n_initial=32, max_iterations=1), evaluator=SerialEvaluator())
    loop.run()
    diverged = [r for r in loop.records if r.status == "diverged"]
    assert diverged and all("non-finite" in r.reason for r in diverged)


def test_ask_tell_protocol():
    p = Quadratic()
    loop = Loop(p, config=fast(n_initial=16, max_iterations=2))
    tasks = loop.ask()
    assert [t.key for t in tasks] == [NOMINAL] + [initial_key(i) for i in range(16)]
    assert loop.ask() == tasks  # asking again before telling repeats the batch
    for t in reversed(tasks):  # completion order does not matter
        loop.tell(t, p.evaluate(np.array(t.x)))
    (t0,) = loop.ask()
    assert t0.key == iteration_key(0) and loop.ask() == [t0]
    assert np.all(np.array(t0.x) >= p.bounds[:, 0]) and np.all(np.array(t0.x) <= p.bounds[:, 1])
    loop.tell(t0, p.evaluate(np.array(t0.x)))
    with pytest.raises(ValueError, match="already told"):
        loop.tell(t0, p.evaluate(np.array(t0.x)))
    with pytest.raises(ValueError, match="not a key"):
        loop.tell(Task("other/1", t0.x), p.evaluate(np.array(t0.x)))
    (t1,) = loop.ask()
    loop.tell(t1, p.evaluate(np.array(t1.x)))
    assert loop.ask() == [] and loop.stop_reason == "max_iterations"


def test_same_seed_same_run_other_seed_differs():
    a = run(Quadratic(), fast(n_initial=16, max_iterations=3)).decisions()
    b = run(Quadratic(), fast(n_initial=16, max_iterations=3)).decisions()
    c = run(Quadratic(), fast(n_initial=16, max_iterations=3, seed=1)).decisions()
    assert a == b and a != c


def test_seeds_differ_by_purpose_and_iteration():
    s = {derive_seed(0, i, p) for i in range(-1, 5) for p in ("train", "search", "tune")}
    assert len(s) == 18


class _InterruptOnCall:
    """Mixin: raises KeyboardInterrupt on the n-th call (simulates Ctrl-C / a kill mid-run)."""

    def __init__(self, n):
        super().__init__()
        self.n, self.calls = n, 0

    def evaluate(self, x):
        self.calls += 1
        if self.calls == self.n:
            raise KeyboardInterrupt
        return super().evaluate(x)


class InterruptAfter(_InterruptOnCall, Quadratic):
    """Quadratic that is interrupted on its n-th call."""


@pytest.mark.parametrize("cut", [5, 22])  # during the initial design / during the iterations
def test_resume_after_interruption_equals_uninterrupted(tmp_path, cut):
    cfg = fast(n_initial=16, max_iterations=5, tuning=TuningConfig(n_trials=2), retune_every=2)
    fp = fingerprint_of(Quadratic())
    with Store(tmp_path / "a.sqlite", fingerprint=fp) as store:
        full = run(Quadratic(), cfg, store)
    p = InterruptAfter(cut)
    with Store(tmp_path / "b.sqlite", fingerprint=fp) as store:
        with pytest.raises(KeyboardInterrupt):
            run(p, cfg, store)
        n_stored = len(store)
    assert n_stored == cut - 1
    q = InterruptAfter(10**9)
    with Store(tmp_path / "b.sqlite", fingerprint=fp, create=False) as store:
        resumed = run(q, cfg, store)
        keys = [r.key for r in store.records()]
    assert q.calls == resumed.n_evaluations - n_stored  # nothing redone
    assert len(keys) == len(set(keys)) == full.n_evaluations  # nothing lost or repeated
    assert resumed.decisions() == full.decisions()  # same decisions, bit for bit


def test_result_json_roundtrip(tmp_path):
    res = run(Quadratic(), fast(n_initial=16, max_iterations=2))
    path = res.save_json(tmp_path / "r.json")
    back = Result.load_json(path)
    assert back.decisions() == res.decisions()
    assert set(res.to_dict()) >= {
        "nominal",
        "best",
        "n_evaluations",
        "n_initial",
        "iterations",
        "stop_reason",
        "history",
    }
    h = res.to_dict()["history"][0]
    assert set(h) >= {"loss", "best_loss", "val_mae", "train_s", "search_s", "simulate_s"}


def test_objective_output_mismatch_rejected():
    from sbo.objective import Objective

    with pytest.raises(ValueError, match="targets"):
        Loop(Quadratic(), Objective(targets=(0.0, 1.0)))
    with pytest.raises(ValueError, match="unknown outputs"):
        Loop(Quadratic(), config=fast(stop=StopConfig(tolerances={"zz": 1.0})))


def test_two_workers_same_decisions_as_serial():
    from sbo.evaluators import make_evaluator

    cfg = fast(n_initial=24, max_iterations=3)
    serial = run(Quadratic(), cfg).decisions()
    ev = make_evaluator(workers=2)
    try:
        pooled = Loop(Quadratic(), config=cfg, evaluator=ev).run().decisions()
    finally:
        ev.close()
    assert pooled == serial


def test_classifier_policy_keeps_proposals_out_of_the_failing_region():
    p = FailingRegion()
    cfg = fast(n_initial=64, max_iterations=5, failure_policy="classifier", feasibility_weight=2.0)
    loop = Loop(p, config=cfg, evaluator=SerialEvaluator())
    loop.run()
    proposals = [r for r in loop.records if r.source == "surrogate"]
    assert len(proposals) == 5 and all(r.ok for r in proposals)


def test_feasibility_model_learns_a_boundary():
    from sbo.models.feasibility import FeasibilityModel

    bounds = np.array([[0.0, 1.0], [0.0, 1.0]])
    X = sobol_points(200, bounds)
    ok = X[:, 0] + X[:, 1] < 1.2
    m = FeasibilityModel().fit(X, ok, seed=0)
    assert m.train_accuracy > 0.95
    Xt = sobol_points(200, bounds, seed=1)
    assert np.mean((m.probability(Xt) > 0.5) == (Xt[:, 0] + Xt[:, 1] < 1.2)) > 0.9


def sobol_points(n, bounds, seed=0):
    from sbo.search.input_search import sobol

    return sobol(n, bounds, seed)


class FailingInterruptAfter(_InterruptOnCall, FailingRegion):
    """FailingRegion that is interrupted on its n-th call."""


def test_resume_with_failures_and_classifier_equals_uninterrupted(tmp_path):
    cfg = fast(n_initial=40, max_iterations=4, failure_policy="classifier")
    fp = fingerprint_of(FailingRegion())
    with Store(tmp_path / "a.sqlite", fingerprint=fp) as store:
        full = run(FailingRegion(), cfg, store)
    with Store(tmp_path / "b.sqlite", fingerprint=fp) as store:
        with pytest.raises(KeyboardInterrupt):
            run(FailingInterruptAfter(43), cfg, store)
    with Store(tmp_path / "b.sqlite", fingerprint=fp, create=False) as store:
        resumed = run(FailingInterruptAfter(10**9), cfg, store)
    assert full.n_failed > 0
    assert resumed.decisions() == full.decisions()


def test_loop_ignores_baseline_records_in_a_shared_store(tmp_path):
    from sbo.landing.standin import get_problem
    from sbo.methods.surrogate import Loop
    from sbo.store.store import EvaluationRecord, Store

    problem = get_problem("quadratic")
    with Store(tmp_path / "s.sqlite") as store:
        x = tuple(float(v) for v in problem.bounds.mean(axis=1))
        store.add(
            EvaluationRecord(
                key=baseline_key("sobol", 0),
                run_id="default",
                iteration=0,
                source="baseline",
                seed=0,
                inputs=x,
                outputs=tuple(0.0 for _ in problem.output_names),
                status="ok",
                reason="",
                wall_s=0.0,
            )
        )
        loop = Loop(problem, store=store)
        assert loop.records == []
        assert loop.best_record() is None


def test_without_a_store_the_loop_uses_an_in_memory_store_with_the_same_result(tmp_path):
    cfg = fast(n_initial=16, max_iterations=3, tuning=TuningConfig(n_trials=2), retune_every=2)
    loop = Loop(Quadratic(), config=cfg, evaluator=SerialEvaluator())
    assert isinstance(loop.store, Store) and loop.store.in_memory and loop.run_id == "default"
    mem = loop.run()
    with Store(tmp_path / "s.sqlite", fingerprint=fingerprint_of(Quadratic())) as store:
        filed = run(Quadratic(), cfg, store)
        assert loop.store.digest() == store.digest()  # same records (wall times aside)
        assert [r.seq for r in loop.store.records()] == [r.seq for r in store.records()]
        for key in ("stop_reason", "hyper/latest", "config", "objective"):
            assert loop.store.get_meta(key) == store.get_meta(key)
    assert mem.decisions() == filed.decisions()
    with Store(MEMORY) as shared:  # an explicit in-memory store is just a store
        Loop(Quadratic(), config=cfg, store=shared, evaluator=SerialEvaluator()).run()
        assert shared.digest() == loop.store.digest()
