"""Baselines (Sobol search, BoTorch GP, CMA-ES) behind ``--method``: contract, determinism,
storage and resume, driven through :func:`sbo.methods.make_method`."""

import math

import numpy as np
import pytest

from sbo.config import LoopConfig, StopConfig, TuningConfig
from sbo.landing.standin import FailingRegion
from sbo.methods import make_method
from sbo.methods.baselines import BoTorchGP, CMAESSearch, SobolSearch, initial_records, to_unit
from sbo.methods.baselines.common import record_loss
from sbo.problems.analytic import Quadratic
from sbo.search.input_search import sobol
from sbo.store.keys import NOMINAL, baseline_key, is_initial_data
from sbo.store.store import MEMORY, Store, fingerprint_of

GP = {"num_restarts": 2, "raw_samples": 64, "maxiter": 30}
FAST = {
    "botorch": GP,
    "botorch-constrained": GP,
    "botorch-composite": {**GP, "mc_samples": 16},
    "sobol": {},
    "cmaes": {},
    "cmaes-resample": {},
}
#: the baselines covered here (``--method`` names with fast options above)
NAMES = sorted(FAST)


def config(n_initial: int, budget: int, seed: int = 0) -> LoopConfig:
    """The budget as the only stop (a baseline runs all of it)."""
    stop = StopConfig(tolerances=None, patience=0, repeat_tol=0.0)
    return LoopConfig(
        n_initial=n_initial,
        max_iterations=budget,
        seed=seed,
        stop=stop,
        tuning=TuningConfig(n_trials=0),
    )


def method(name, problem, n_initial, budget, seed=0, store=None, options=None):
    """The baseline method ``name`` (fast options) for a run of ``config(...)``."""
    cfg = config(n_initial, budget, seed)
    opts = {**FAST[name], **(options or {})}
    return make_method(name, problem, config=cfg, options=opts, store=store)


def drive(name, problem, n_initial, budget, seed=0, store=None, options=None):
    """Run the method; (its initial data, its queries in order)."""
    m = method(name, problem, n_initial, budget, seed, store, options)
    m.run()
    recs = sorted(m.records, key=lambda r: r.key)
    return [r for r in recs if is_initial_data(r.key)], [
        r for r in recs if not is_initial_data(r.key)
    ]


# ---------------------------------------------------------------------------------- contract
@pytest.mark.parametrize("name", NAMES)
class TestContract:
    def test_in_bounds_and_records_are_baseline(self, name):
        p = Quadratic()
        _, out = drive(name, p, 8, 6)
        assert [r.key for r in out] == [baseline_key(name, i) for i in range(6)]
        assert all(r.source == "baseline" and r.iteration == i for i, r in enumerate(out))
        X = np.asarray([r.inputs for r in out])
        assert np.all(X >= p.bounds[:, 0]) and np.all(X <= p.bounds[:, 1])

    def test_deterministic_with_the_same_seed(self, name):
        p = Quadratic()
        a = [r.inputs for r in drive(name, p, 8, 3, seed=3)[1]]
        b = [r.inputs for r in drive(name, p, 8, 3, seed=3)[1]]
        assert a == b

    def test_improves_on_the_initial_best(self, name):
        p = Quadratic()
        obj = p.default_objective()
        # seed 4: the nominal (loss 0.13) is the best initial point; Sobol search continues the
        # design's own sequence, so the improvement it finds depends on the seed
        init, out = drive(name, p, 6, 6 if name.startswith("botorch") else 16, seed=4)
        best0 = min(record_loss(r, obj) for r in init)
        assert min(record_loss(r, obj) for r in out) < best0

    def test_ask_is_idempotent_and_tell_checks_the_point(self, name):
        b = method(name, Quadratic(), 8, 1).baseline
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
        _, out = drive(name, p, 16, 2)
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
    b = CMAESSearch(2, 0)
    b.start(np.array([[0.2, 0.3], [0.7, 0.9], [0.5, 0.1]]), [1.0, math.inf, 0.5])
    np.testing.assert_array_equal(b.x0, [0.5, 0.1])


def test_gp_failure_policies():
    U, L = np.array([[0.1, 0.1], [0.5, 0.5], [0.9, 0.9]]), [1.0, math.inf, 3.0]
    ex = BoTorchGP(2, 0, failure_policy="exclude", **GP)
    ex.start(U, L)
    assert len(ex.training_data()[0]) == 2
    pen = BoTorchGP(2, 0, failure_policy="penalty", **GP)
    pen.start(U, L)
    np.testing.assert_array_equal(pen.training_data()[1], [1.0, 3.0, 3.0])


def test_gp_leaves_global_torch_state_alone():
    import torch

    torch.manual_seed(123)
    before = torch.random.get_rng_state().clone()
    threads = torch.get_num_threads()
    drive("botorch", Quadratic(), 6, 1)
    assert torch.equal(torch.random.get_rng_state(), before)
    assert torch.get_num_threads() == threads


def test_stored_with_source_baseline_and_resumed_without_resimulating(tmp_path):
    p = Quadratic()
    path = tmp_path / "s.sqlite"
    with Store(path, run_id="seed0", fingerprint=fingerprint_of(p)) as store:
        drive("cmaes", p, 8, 3, store=store)
        keys = [r.key for r in store.records() if r.source == "baseline" and r.key != NOMINAL]
        assert keys == [baseline_key("cmaes", i) for i in range(3)]

    class Counting(Quadratic):
        calls = 0

        def evaluate(self, x):
            Counting.calls += 1
            return super().evaluate(x)

    with Store(path, run_id="seed0") as store:
        _, out = drive("cmaes", Counting(), 8, 5, store=store)
        assert Counting.calls == 2  # three replayed, two new
        assert [r.key for r in out] == [baseline_key("cmaes", i) for i in range(5)]
        assert len(initial_records(store.records())) == 9


def test_replay_with_another_seed_is_refused():
    p = Quadratic()
    store = Store(MEMORY, run_id="r")
    drive("cmaes", p, 8, 2, store=store, options={"seed": 1})  # the baseline's own seed
    with pytest.raises(RuntimeError, match="other inputs"):
        drive("cmaes", p, 8, 4, store=store, options={"seed": 2})
