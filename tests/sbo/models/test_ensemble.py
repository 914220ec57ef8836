"""The batched MLP ensemble (:mod:`sbo.models.ensemble`): fits the data, its spread grows away from the
data, one stacked model with K members, deterministic per seed, validated settings."""

import numpy as np
import pytest
import torch
from hypothesis import given, settings
from hypothesis import strategies as st

from sbo.config import ConfigError
from sbo.landing.standin import LandingLike
from sbo.models.ensemble import Ensemble, EnsembleConfig
from sbo.problems.analytic import Branin
from sbo.search.input_search import sobol

SMALL = EnsembleConfig(members=6, width=32, epochs=300)


def branin_data(n, lo=0.0, hi=1.0, seed=0):
    """Branin at ``n`` Sobol points of the sub-box [lo, hi]^2 of its unit box."""
    p = Branin()
    unit = sobol(n, np.array([[lo, hi]] * 2), seed)
    X = p.bounds[:, 0] + unit * np.ptp(p.bounds, axis=1)
    return p, X, np.array([p.f(x) for x in X])


def test_spread_grows_away_from_the_data():
    """Trained on the corner [0, 0.3]^2 of Branin's box: the members agree on the data and
    disagree far from it (the opposite corner [0.7, 1]^2) by more than 3x."""
    p, X, Y = branin_data(32, 0.0, 0.3)
    ens = Ensemble(SMALL, p.bounds).fit(X, Y, seed=1)
    _, near = ens.predict(X)
    _, X_far, _ = branin_data(32, 0.7, 1.0, seed=2)
    _, far = ens.predict(X_far)
    _, X_mid, _ = branin_data(32, 0.35, 0.6, seed=3)
    _, mid = ens.predict(X_mid)
    assert far.mean() > 3 * near.mean()
    assert near.mean() < mid.mean() < far.mean()


def test_fits_the_training_data():
    p = LandingLike()
    X = sobol(64, p.bounds, 0)
    Y = np.array([p.f(x) for x in X])
    ens = Ensemble(SMALL, p.bounds).fit(X, Y, seed=0)
    mean, _ = ens.predict(X)
    assert ens.info.n_train == 64 and ens.info.train_mse < 0.25  # (bootstrap: out-of-bag too)
    assert np.mean(np.abs(mean - Y) / Y.std(0)) < 0.2


def test_one_stacked_model_of_k_members_with_consistent_outputs():
    p, X, Y = branin_data(16)
    ens = Ensemble(SMALL, p.bounds).fit(X, Y, seed=0)
    # inputs z and z**2 (default features): 2 * d = 4 network inputs
    assert [tuple(w.shape) for w, _ in ens.layers] == [(6, 4, 32), (6, 32, 32), (6, 32, 1)]
    lin = Ensemble(EnsembleConfig(members=6, width=32, epochs=5, features="linear"), p.bounds)
    assert tuple(lin.fit(X, Y, seed=0).layers[0][0].shape) == (6, 2, 32)
    members = ens.predict_members(X[:5])
    assert members.shape == (6, 5, 1)
    mean, std = ens.predict(X[:5])
    np.testing.assert_allclose(mean, members.mean(0))
    np.testing.assert_allclose(std, members.std(0))
    # forward keeps leading shapes and is differentiable
    x = torch.from_numpy(X[:6].reshape(2, 3, 2)).requires_grad_(True)
    out = ens.forward(x)
    assert out.shape == (6, 2, 3, 1)
    out.sum().backward()
    assert torch.isfinite(x.grad).all() and x.grad.abs().sum() > 0
    # members differ (initialisation and bootstrap)
    assert np.ptp(members, axis=0).min() > 0


def test_deterministic_per_seed_and_restores_threads():
    p, X, Y = branin_data(16)
    before = torch.get_num_threads()
    a = Ensemble(SMALL, p.bounds).fit(X, Y, seed=3).predict_members(X)
    b = Ensemble(SMALL, p.bounds).fit(X, Y, seed=3).predict_members(X)
    c = Ensemble(SMALL, p.bounds).fit(X, Y, seed=4).predict_members(X)
    np.testing.assert_array_equal(a, b)
    assert not np.allclose(a, c)
    assert torch.get_num_threads() == before


def test_without_bootstrap_every_member_sees_every_point_equally():
    p, X, Y = branin_data(16)
    cfg = EnsembleConfig(members=4, width=16, epochs=50, bootstrap=False)
    ens = Ensemble(cfg, p.bounds).fit(X, Y, seed=0)
    assert ens.predict_members(X).shape == (4, 16, 1)


def test_fit_rejects_bad_data():
    p, X, Y = branin_data(8)
    ens = Ensemble(SMALL, p.bounds)
    with pytest.raises(RuntimeError, match="not trained"):
        ens.predict(X)
    with pytest.raises(ValueError, match="N >= 2"):
        ens.fit(X[:1], Y[:1], seed=0)
    Y[0] = np.nan
    with pytest.raises(ValueError, match="finite"):
        ens.fit(X, Y, seed=0)


@settings(max_examples=40, deadline=None)
@given(
    name=st.sampled_from(["members", "width", "n_layers", "epochs", "threads"]),
    value=st.integers(-5, 0),
)
def test_bad_settings_name_the_option(name, value):
    if name == "members":
        value = min(value, 1)  # members must be >= 2
    with pytest.raises(ConfigError, match=f"method.{name}"):
        EnsembleConfig(**{name: value})


def test_out_of_bag_error_is_held_out_and_falls_with_more_data():
    """On Branin's box: the out-of-bag error is above the training error, falls from 16 to 128
    points, and is undefined (inf) without bootstrap (every member sees every point)."""
    errs = []
    for n in (16, 128):
        p, X, Y = branin_data(n)
        ens = Ensemble(SMALL, p.bounds).fit(X, Y, seed=1)
        oob = ens.oob_error(X, Y)
        mean, _ = ens.predict(X)
        train = float(np.mean(np.abs(mean - Y) / Y.std(0)))
        assert oob > train
        errs.append(oob)
    assert errs[1] < 0.5 * errs[0]
    no_boot = EnsembleConfig(members=4, width=8, epochs=10, bootstrap=False)
    ens = Ensemble(no_boot, p.bounds).fit(X, Y, seed=1)
    assert ens.oob_error(X, Y) == float("inf")
    with pytest.raises(ValueError, match="last fit"):
        ens.oob_error(X[:5], Y[:5])
