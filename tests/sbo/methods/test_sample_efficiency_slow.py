"""Longer studies (``pytest -m slow``): sample efficiency against quasi-random search."""

import numpy as np
import pytest

from sbo.config import LoopConfig, SearchConfig, StopConfig, TuningConfig
from sbo.evaluators import SerialEvaluator
from sbo.landing.standin import LandingLike
from sbo.methods.surrogate import Loop
from sbo.search.input_search import sobol

pytestmark = pytest.mark.slow


def test_beats_sobol_search_at_equal_budget_over_seeds():
    p, n0, iters = LandingLike(), 150, 20
    obj = p.default_objective()
    ours, rand = [], []
    for seed in range(3):
        cfg = LoopConfig(
            n_initial=n0,
            max_iterations=iters,
            seed=seed,
            tuning=TuningConfig(n_trials=6),
            search=SearchConfig(starts=100, steps=300),
            stop=StopConfig(patience=0),
        )
        res = Loop(p, config=cfg, evaluator=SerialEvaluator()).run()
        ours.append(res.best.loss)
        X = sobol(n0 + iters + 1, p.bounds, 1000 + seed)
        rand.append(min(obj(p.f(x)) for x in X))
    assert np.mean(ours) < 0.5 * np.mean(rand), (ours, rand)
