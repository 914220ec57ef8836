"""The recorded search is the product's search, and its paths stay in the box."""

import numpy as np

from sbo.config import SearchConfig
from sbo.landing.standin import LandingLike
from sbo.landing.studies.paths import recorded_search
from sbo.models.feasibility import FeasibilityModel
from sbo.models.surrogate import Surrogate
from sbo.search.input_search import InputSearch, sobol


def _model():
    p = LandingLike()
    X = sobol(64, p.bounds, 1)
    Y = np.array([p.f(x) for x in X])
    sur = Surrogate().fit(X, Y, seed=1)
    feas = FeasibilityModel(steps=50).fit(X, X[:, 0] < X[:, 0].mean() + 40, seed=2)
    return p, sur, feas


def test_all_inputs_free_gives_the_product_candidates():
    p, sur, feas = _model()
    cfg = SearchConfig(starts=12, steps=40)
    obj = p.default_objective()
    ref = InputSearch(cfg).run(sur, obj, p.bounds, 7, feasibility=feas, feasibility_weight=0.5)
    rec = recorded_search(sur, obj, p.bounds, 7, cfg, feasibility=feas, feasibility_weight=0.5)
    order = np.argsort(rec.losses, kind="stable")
    assert np.array_equal(ref.candidates, rec.candidates[order])
    assert np.array_equal(ref.losses, rec.losses[order])
    assert np.array_equal(ref.x, rec.candidates[rec.winner])
    assert rec.paths.shape == (12, 41, 13) and rec.path_losses.shape == (12, 41)
    assert np.allclose(rec.paths[:, 0], sobol(12, p.bounds, 7))
    # the recorded paths end where InputSearch.run ends: each start's best iterate (its first
    # minimum) is its candidate, bit for bit
    best = rec.paths[np.arange(12), np.argmin(rec.path_losses, axis=1)]
    assert np.array_equal(best, rec.candidates)


def test_two_free_inputs_move_only_those_and_stay_in_bounds():
    p, sur, _ = _model()
    base = p.bounds.mean(axis=1)
    cfg = SearchConfig(starts=10, steps=60, lr=0.05)
    rec = recorded_search(sur, p.default_objective(), p.bounds, 3, cfg, free=(1, 6), base=base)
    assert rec.paths.shape == (10, 61, 2)
    fixed = [j for j in range(13) if j not in (1, 6)]
    assert np.array_equal(rec.candidates[:, fixed], np.tile(base[fixed], (10, 1)))
    lo, hi = p.bounds[[1, 6], 0], p.bounds[[1, 6], 1]
    assert np.all(rec.paths >= lo) and np.all(rec.paths <= hi)
    # each start keeps the best point it visited: never worse than where it started
    assert np.all(rec.path_losses.min(axis=1) <= rec.path_losses[:, 0])
    assert rec.losses[rec.winner] == rec.losses.min()
    best = rec.paths[np.arange(10), np.argmin(rec.path_losses, axis=1)]
    assert np.array_equal(best, rec.candidates[:, [1, 6]])
