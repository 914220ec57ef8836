"""search_proposal's hooks: fine-tuning from a trained network and the classifier's records."""

import numpy as np

from sbo.config import LoopConfig, SearchConfig, TrainConfig
from sbo.landing.standin import FailingRegion
from sbo.methods.proposal import feasibility_model, search_proposal, training_data
from sbo.models.surrogate import HyperParams, Surrogate
from sbo.search.input_search import InputSearch, sobol
from sbo.seeds import derive_seed
from sbo.store.keys import initial_key
from sbo.store.records import EvaluationRecord

CFG = LoopConfig(
    train=TrainConfig(max_epochs=40, patience=10), search=SearchConfig(starts=8, steps=40)
)


def records(p, n, seed, run_id="r"):
    X = sobol(n, p.bounds, seed)
    return [
        EvaluationRecord.from_outcome(initial_key(j), run_id, -1, "initial", seed, x, p.evaluate(x))
        for j, x in enumerate(X)
    ]


def data(p, recs):
    return training_data(recs, p.default_objective(), CFG.failure_policy, 13, 3)


def propose(p, recs, hyper, **kw):
    X, Y = data(p, recs)
    kw = {"records": recs, "config": CFG, "objective": p.default_objective(), **kw}
    return search_proposal(3, X, Y, hyper, bounds=p.bounds, **kw)


def test_init_fine_tunes_the_given_network():
    p = FailingRegion()
    prior = Surrogate(HyperParams(width=32), CFG.train).fit(*data(p, records(p, 60, 1)), seed=5)
    recs = records(p, 30, 2)
    x, stats = propose(p, recs, prior.hyper, init=prior)
    # by hand: the product's fine-tuning, classifier and search, with the proposal's seeds
    X, Y = data(p, recs)
    sur = Surrogate(prior.hyper, CFG.train).fit(X, Y, derive_seed(CFG.seed, 3, "train"), init=prior)
    feas = feasibility_model(recs, CFG, 3)
    assert feas is not None  # the design has failures: the classifier takes part
    ref = InputSearch(CFG.search).run(
        sur,
        p.default_objective(),
        p.bounds,
        derive_seed(CFG.seed, 3, "search"),
        np.asarray([r.inputs for r in recs]),
        feasibility=feas,
        feasibility_weight=CFG.feasibility_weight,
    )
    assert np.array_equal(x, ref.x)
    assert stats["val_mae"] == list(sur.info.val_mae) and stats["hyper"] == prior.hyper.to_dict()
    fresh, _ = propose(p, recs, prior.hyper)
    assert not np.array_equal(x, fresh)


def test_classifier_records_default_to_the_records_and_can_add_others():
    p = FailingRegion()
    recs = [r for r in records(p, 40, 2) if r.ok]  # no failure: no classifier
    prior = records(p, 40, 7, run_id="prior")  # failures: a classifier
    hyper = HyperParams(width=32)
    x, _ = propose(p, recs, hyper)
    assert np.array_equal(x, propose(p, recs, hyper, classifier_records=recs)[0])
    with_prior, _ = propose(p, recs, hyper, classifier_records=[*prior, *recs])
    assert not np.array_equal(x, with_prior)
