"""MLP surrogate: contract, held-out accuracy on a smooth function, tuning."""

import numpy as np
import pytest

from sbo.models.surrogate import HyperParams, Surrogate, TrainConfig
from sbo.models.tuning import TuningConfig, tune
from sbo.search.input_search import sobol
from sbo.testing import SurrogateContract


class TestSurrogateContract(SurrogateContract):
    @pytest.fixture
    def make_surrogate(self):
        return lambda: Surrogate(HyperParams(width=32), TrainConfig(max_epochs=150, patience=20))


def smooth(X):
    return np.c_[np.sin(2 * X[:, 0]) + X[:, 1] ** 2, X[:, 0] * X[:, 2] - 0.5 * X[:, 3]]


def test_heldout_mae_smooth_function():
    bounds = np.array([[-1.0, 1.0]] * 4)
    X, Xt = sobol(400, bounds, 0), sobol(300, bounds, 1)
    s = Surrogate(HyperParams(width=64, lr=5e-3), TrainConfig(max_epochs=300, patience=30))
    s.fit(X, smooth(X), seed=0)
    mae = np.abs(s.predict(Xt) - smooth(Xt)).mean(0)
    spread = smooth(Xt).std(0)
    assert np.all(mae < 0.1 * spread), (mae, spread)
    assert len(s.info.val_mae) == 2 and s.info.n_train + s.info.n_val == 400


def test_fit_rejects_bad_data():
    with pytest.raises(ValueError, match="finite"):
        Surrogate().fit(np.zeros((5, 2)), np.array([[np.nan]] * 5), seed=0)
    with pytest.raises(ValueError, match="N >= 2"):
        Surrogate().fit(np.zeros((1, 2)), np.zeros((1, 1)), seed=0)
    with pytest.raises(RuntimeError, match="not trained"):
        Surrogate().predict(np.zeros((1, 2)))


def test_hyperparams_validation():
    with pytest.raises(ValueError):
        HyperParams(n_layers=0)
    with pytest.raises(ValueError):
        HyperParams(lr=0)
    with pytest.raises(ValueError):
        TrainConfig(val_fraction=1.0)


def test_tune_deterministic_and_in_space():
    bounds = np.array([[-1.0, 1.0]] * 4)
    X = sobol(100, bounds, 0)
    cfg = TuningConfig(n_trials=3, layers=(1, 2), width=(8, 32), batch_sizes=(32, 64))
    train = TrainConfig(max_epochs=40, patience=10)
    a = tune(X, smooth(X), seed=5, config=cfg, train=train)
    b = tune(X, smooth(X), seed=5, config=cfg, train=train)
    assert a.hyper == b.hyper and a.value == b.value and a.n_trials == 3
    assert 1 <= a.hyper.n_layers <= 2 and 8 <= a.hyper.width <= 32
    assert tune(X, smooth(X), 0, TuningConfig(n_trials=0)).hyper == HyperParams()


def test_import_sbo_has_no_torch_side_effects():
    import subprocess
    import sys

    code = (
        "import sys, sbo; sbo.Objective; sbo.LoopConfig; "
        "assert 'torch' not in sys.modules, 'import sbo imported torch'; "
        "import torch; n = torch.get_num_threads(); s = torch.random.initial_seed(); "
        "sbo.Loop, sbo.Surrogate, sbo.InputSearch; "
        "assert torch.get_num_threads() == n and torch.random.initial_seed() == s"
    )
    subprocess.run([sys.executable, "-c", code], check=True)


def test_on_epoch_sees_every_epoch_and_leaves_the_training_unchanged():
    X = sobol(120, np.array([[-1.0, 1.0]] * 4), 4)
    Y = smooth(X)
    cfg = TrainConfig(max_epochs=40, patience=6)
    plain = Surrogate(HyperParams(), cfg).fit(X, Y, seed=5)
    seen = []
    watched = Surrogate(HyperParams(), cfg).fit(
        X, Y, seed=5, on_epoch=lambda e, net, tr, val, xv, yv: seen.append((e, tr, val))
    )
    assert np.array_equal(plain.predict(X), watched.predict(X))
    assert [e for e, _, _ in seen] == list(range(1, plain.info.epochs + 1))
    assert min(v for _, _, v in seen) == pytest.approx(plain.info.val_mae_std)
    assert all(tr > 0 for _, tr, _ in seen)


def test_init_fine_tunes_from_a_trained_surrogate():
    """With init the prior's settings and scaling are kept, and one epoch from its weights
    predicts far better than one epoch from a fresh network."""
    X = sobol(120, np.array([[-1.0, 1.0]] * 4), 6)
    Y = smooth(X)
    prior = Surrogate(HyperParams(width=24), TrainConfig(max_epochs=80)).fit(X, Y, seed=1)
    one = TrainConfig(max_epochs=1, patience=1)
    tuned = Surrogate(HyperParams(), one).fit(X[:60], Y[:60], seed=2, init=prior)
    fresh = Surrogate(HyperParams(width=24), one).fit(X[:60], Y[:60], seed=2)
    assert tuned.hyper == prior.hyper
    assert np.array_equal(tuned._y_mean, prior._y_mean)
    err = [np.abs(m.predict(X) - Y).mean() for m in (tuned, fresh)]
    assert err[0] < 0.5 * err[1]
