"""The recorded training is the product's training; metrics, knee and binned index by number."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from sbo.config import HyperParams, TrainConfig
from sbo.landing.studies.config import StudyConfig
from sbo.landing.studies.datasize import knee
from sbo.landing.studies.sensitivity import binned_index
from sbo.landing.studies.training import RecordingSurrogate, score_predictions
from sbo.models.surrogate import Surrogate


def _data(n=120, d=5, seed=0):
    rng = np.random.default_rng(seed)
    X = rng.random((n, d))
    Y = np.c_[X @ rng.random(d), np.sin(3 * X @ rng.random(d))]
    return X, Y


def test_recording_surrogate_is_the_product_training():
    X, Y = _data()
    cfg = TrainConfig(max_epochs=60, patience=8)
    ref = Surrogate(HyperParams(), cfg).fit(X, Y, seed=3)
    rec = RecordingSurrogate(HyperParams(), cfg).fit(X, Y, seed=3, X_test=X[:30], Y_test=Y[:30])
    assert np.array_equal(ref.predict(X), rec.predict(X))
    assert rec.info.val_mae == ref.info.val_mae
    assert (rec.info.epochs, rec.info.best_epoch) == (ref.info.epochs, ref.info.best_epoch)
    assert [h["epoch"] for h in rec.history] == list(range(1, rec.info.epochs + 1))
    kept = rec.history[rec.info.best_epoch - 1]
    assert np.allclose(kept["val_mae"], ref.info.val_mae, rtol=1e-12)
    assert min(h["val_loss"] for h in rec.history) == pytest.approx(ref.info.val_mae_std)
    assert len(kept["test_mae"]) == 2 and all(v > 0 for v in kept["test_mae"])


def test_fine_tuning_starts_from_the_prior_network():
    X, Y = _data()
    cfg = TrainConfig(max_epochs=1, patience=1)
    prior = Surrogate(HyperParams(width=32), TrainConfig(max_epochs=80)).fit(X, Y, seed=1)
    tuned = RecordingSurrogate(HyperParams(), cfg).fit(X[:40], Y[:40], seed=2, init=prior)
    fresh = RecordingSurrogate(HyperParams(width=32), cfg).fit(X[:40], Y[:40], seed=2)
    assert tuned.hyper.width == 32  # the prior's architecture
    err_tuned = np.abs(tuned.predict(X) - Y).mean()
    err_fresh = np.abs(fresh.predict(X) - Y).mean()
    assert err_tuned < 0.5 * err_fresh  # one epoch from the prior beats one from scratch


def test_scores_by_number():
    A = np.array([[0.0, 10.0], [1.0, 20.0], [2.0, 30.0], [3.0, 40.0]])
    m = score_predictions(A, A)
    assert m["mae"] == [0.0, 0.0] and m["total"] == 0.0 and m["r"] == pytest.approx([1.0, 1.0])
    const = np.tile(np.median(A, axis=0), (4, 1))
    assert score_predictions(const, A)["nmae"] == pytest.approx([1.0, 1.0])  # a constant scores 1
    m = score_predictions(A + [0.5, -2.0], A)
    assert m["mae"] == pytest.approx([0.5, 2.0])


def test_knee_of_a_curve_that_flattens_at_400():
    sizes = [50, 100, 200, 400, 800, 1600]
    assert knee(sizes, [1.0, 0.7, 0.45, 0.3, 0.28, 0.27]) == 400
    assert knee(sizes, [1.0, 0.8, 0.6, 0.4, 0.2, 0.0]) is None  # a straight line has no knee
    assert knee([10, 20], [1.0, 0.5]) is None


@settings(max_examples=40, deadline=None)
@given(st.lists(st.floats(0.01, 10.0), min_size=3, max_size=8))
def test_knee_is_an_interior_size_or_none(values):
    sizes = [25 * 2**k for k in range(len(values))]
    k = knee(sizes, values)
    assert k is None or k in sizes[1:-1]


def test_binned_index_by_number():
    rng = np.random.default_rng(0)
    x = rng.random(4000)
    assert binned_index(x, x, 10) > 0.97
    assert binned_index(x, rng.random(4000), 10) < 0.01
    assert 0.2 < binned_index(x, x + rng.normal(0, 0.3, 4000), 10) < 0.6
    assert binned_index(x, np.ones(4000), 10) == 0.0


@settings(max_examples=30, deadline=None)
@given(st.lists(st.integers(-5, 3000), min_size=1, max_size=6))
def test_study_config_rejects_bad_sizes(sizes):
    good = sizes == sorted(set(sizes)) and min(sizes) >= 4
    if good:
        assert StudyConfig(sizes=tuple(sizes)).sizes == tuple(sizes)
    else:
        with pytest.raises(ValueError, match="sizes"):
            StudyConfig(sizes=tuple(sizes))


def test_study_config_names_the_field():
    with pytest.raises(ValueError, match="grid"):
        StudyConfig(grid=1)
    with pytest.raises(ValueError, match="n_test"):
        StudyConfig(n_test=0)
    assert StudyConfig.smoke().loop.max_iterations == 2
