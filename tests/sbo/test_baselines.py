"""Baselines (Sobol search, BoTorch GP, CMA-ES): contract, determinism, storage, and the
benchmark's summary numbers on hand-made curves."""

import math

import numpy as np
import pytest

from sbo.landing.standin import FailingRegion
from sbo.methods.baselines import (
    BASELINES,
    SobolSearch,
    initial_records,
    make_baseline,
    record_loss,
    run_baseline,
    to_unit,
)
from sbo.methods.baselines.curves import (
    band,
    best_so_far,
    curves_from_records,
    queries_to_reach,
    reduction_vs_nominal,
    speedup,
    summarize,
)
from sbo.problems.analytic import Quadratic
from sbo.problems.protocol import Outcome
from sbo.search.input_search import sobol
from sbo.store.keys import NOMINAL, baseline_key, initial_key, iteration_key, source_of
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


# ---------------------------------------------------------------------------------- summary
def test_best_so_far_and_padding():
    c = best_so_far(0.5, [0.6, 0.4, 0.45], budget=5)
    np.testing.assert_array_equal(c, [0.5, 0.5, 0.4, 0.4, 0.4, 0.4])
    np.testing.assert_array_equal(best_so_far(0.5, [], 2), [0.5, 0.5, 0.5])
    np.testing.assert_array_equal(best_so_far(0.5, [math.inf, 0.1], 2), [0.5, 0.5, 0.1])
    with pytest.raises(ValueError):
        best_so_far(0.5, [0.1, 0.1, 0.1], 2)


def test_queries_to_reach_and_the_papers_speedup():
    # the paper's example: Sobol needs 30 queries for 0.16 -> 0.13, ours 5: six times faster
    sobol_curve = np.concatenate([np.linspace(0.16, 0.13, 31), np.full(20, 0.13)])
    ours = np.concatenate([np.linspace(0.16, 0.13, 6), np.full(45, 0.11)])
    assert queries_to_reach(sobol_curve, 0.13) == 30
    assert queries_to_reach(ours, 0.13) == 5
    assert queries_to_reach(ours, 0.01) is None
    sp = speedup(sobol_curve, ours, n=30)
    assert sp["level"] == pytest.approx(0.13)
    assert (sp["q_reference"], sp["q_method"]) == (30, 5)
    assert sp["ratio"] == pytest.approx(6.0)
    flat = np.full(10, 0.2)  # reference never improved: nothing to reach, ratio undefined
    assert speedup(flat, ours[:10], n=9)["ratio"] is None
    assert speedup(sobol_curve, np.full(51, 0.2), n=30)["ratio"] is None


def test_band_and_summary_on_a_hand_made_example():
    curves = {
        "sobol": np.array([[1.0, 0.9, 0.8], [1.0, 1.0, 0.6]]),
        "ours": np.array([[1.0, 0.5, 0.5], [1.0, 0.7, 0.4]]),
    }
    mean, std = band(curves["ours"])
    np.testing.assert_allclose(mean, [1.0, 0.6, 0.45])
    np.testing.assert_allclose(std, [0.0, math.sqrt(0.02), math.sqrt(0.005)])
    s = summarize(curves, nominal_losses=[2.0, 1.0], ks=(1, 2, 5), n=2)
    assert s["ks"] == [1, 2] and s["n"] == 2 and s["budget"] == 2  # k=5 > budget: dropped
    ours = s["methods"]["ours"]
    assert ours["best_at"][1]["mean"] == pytest.approx(0.6)
    assert ours["final"]["median"] == pytest.approx(0.45)
    # reduction per seed: 1 - 0.5/2 = 75 %, 1 - 0.4/1 = 60 %
    assert ours["reduction_vs_nominal"]["mean"] == pytest.approx(67.5)
    # mean curves: sobol [1, .95, .7] reaches .7 at k=2; ours [1, .6, .45] at k=1 -> 2x
    assert ours["speedup_mean_curve"]["ratio"] == pytest.approx(2.0)
    # per seed: levels .8 (ours 1 query, sobol 2) and .6 (ours 2: .7 then .4; sobol 2) -> 2x, 1x
    assert ours["speedup_per_seed"]["ratios"] == [2.0, 1.0]
    assert ours["speedup_per_seed"]["reached"] == 2
    assert s["methods"]["sobol"]["speedup_mean_curve"]["ratio"] == pytest.approx(1.0)
    assert reduction_vs_nominal(0.0, 0.1) != reduction_vs_nominal(0.0, 0.1)  # nan


def test_curves_from_records_separates_the_methods():
    p = Quadratic()
    obj = p.default_objective()

    def rec(key, y):
        out = Outcome((y,)) if y is not None else Outcome.failure("crashed", "x")
        return EvaluationRecord.from_outcome(key, "r", 0, source_of(key), 0, (0.0, 0.0), out)

    recs = [
        rec(NOMINAL, 0.9),
        rec(initial_key(0), 0.5),
        rec(initial_key(1), None),
        rec(iteration_key(0), 0.3),
        rec(iteration_key(1), 0.4),
        rec(baseline_key("sobol", 0), 0.45),
        rec(baseline_key("sobol", 1), None),
        rec(baseline_key("sobol", 2), 0.1),
    ]
    res = curves_from_records(recs, obj, budget=3, methods=("ours", "sobol"))
    assert res["nominal_loss"] == pytest.approx(0.9)
    assert res["initial_best"] == pytest.approx(0.5)
    assert res["n_initial_data"] == 3
    np.testing.assert_allclose(res["curves"]["ours"], [0.5, 0.3, 0.3, 0.3])
    np.testing.assert_allclose(res["curves"]["sobol"], [0.5, 0.45, 0.45, 0.1])
    assert res["n_queries"] == {"ours": 2, "sobol": 3}
    assert res["n_failed"] == {"ours": 0, "sobol": 1}


def test_random_search_queries_is_one_over_the_hit_share():
    from sbo.methods.baselines.curves import random_search_queries

    losses = [0.5, 0.2, math.inf, 0.1, 0.9, 0.3, 0.05, 1.0]
    r = random_search_queries(0.2, losses)
    assert (r["hits"], r["n"], r["queries"]) == (3, 8, pytest.approx(8 / 3))
    assert random_search_queries(0.01, losses)["queries"] is None
    s = summarize({"sobol": np.array([[1.0, 0.2]])}, [2.0], ks=(1,), n=1, random_losses=losses)
    assert s["methods"]["sobol"]["random_search_equivalent"]["queries"] == pytest.approx(8 / 3)


def test_relative_final_and_wins():
    curves = {
        "a": np.array([[1.0, 0.5], [2.0, 2.0], [1.0, 0.8]]),
        "b": np.array([[1.0, 0.6], [2.0, 1.0], [1.0, 0.8]]),
    }
    s = summarize(curves, [4.0, 4.0, 4.0], ks=(1,), n=1)
    assert s["methods"]["a"]["wins"] == 1 and s["methods"]["b"]["wins"] == 1  # seed 2 a tie
    assert s["methods"]["b"]["relative_final"]["mean"] == pytest.approx((0.6 + 0.5 + 0.8) / 3)


def test_queries_to_fraction_of_the_initial_best():
    from sbo.methods.baselines.curves import queries_to_fraction

    c = np.array([[1.0, 0.95, 0.8, 0.8], [2.0, 2.0, 2.0, 2.0], [0.5, 0.4, 0.4, 0.3]])
    t = queries_to_fraction(c, 0.81)  # levels 0.81, 1.62, 0.405
    assert t["queries"] == [2, None, 1]
    assert t["reached"] == 2
    assert t["median"] == 2 and not t["median_censored"]
    t = queries_to_fraction(c, 0.5)  # nobody: median is budget + 1 = 4, a lower bound
    assert t["median"] == 4 and t["median_censored"]


def test_random_to_fraction_uses_each_seeds_initial_best():
    curves = {"sobol": np.array([[1.0, 1.0], [0.5, 0.5]])}
    losses = [0.1, 0.45, 0.85, 2.0, 3.0, math.inf, 4.0, 5.0]
    s = summarize(curves, [9.0, 9.0], ks=(1,), n=1, random_losses=losses, fractions=(0.9,))
    r = s["random_to_fraction"]["0.9"]
    assert r["queries"] == [pytest.approx(8 / 3), pytest.approx(8 / 2)]  # <= 0.9 and <= 0.45
    assert r["median"] == pytest.approx((8 / 3 + 4) / 2)
    s = summarize(curves, [9.0, 9.0], ks=(1,), n=1, random_losses=losses, fractions=(0.1,))
    assert s["random_to_fraction"]["0.1"]["median"] is None  # 0.05 never sampled: infinite
