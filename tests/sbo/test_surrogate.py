"""MLP surrogate: contract, held-out accuracy on a smooth function, tuning."""

import numpy as np
import pytest

from sbo.search import sobol
from sbo.surrogate import HyperParams, Surrogate, TrainConfig
from sbo.testing import SurrogateContract
from sbo.tuning import TuningConfig, tune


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
