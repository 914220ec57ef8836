"""Surrogate training for the analyses: the product's training loop with a per-epoch record.

:class:`RecordingSurrogate` is :class:`sbo.models.surrogate.Surrogate` whose :meth:`~RecordingSurrogate.fit`
is the product's fit (its ``on_epoch`` hook: the same split, initialisation, batch order, early
stopping and best-epoch weights; a test checks the predictions are bit-identical) and records,
every epoch, the validation MAE of each output in physical units and, when given, the MAE on a
held-out test set. It can also start from a trained surrogate's weights and scaling instead of
a fresh initialisation (fine-tuning, used by the warm-start re-design).

:func:`score_predictions` scores a surrogate on held-out data: MAE per output (physical units), the
MAE normalised by the mean absolute deviation of the test outputs around their median (1 = no
better than predicting a constant), their mean over the outputs (the "total"), and Pearson r.
"""

from __future__ import annotations

from typing import Any

import numpy as np
import torch

from sbo.config import HyperParams, TrainConfig
from sbo.models.surrogate import Surrogate

__all__ = ["RecordingSurrogate", "fit_surrogate", "score_predictions"]


class RecordingSurrogate(Surrogate):
    """A :class:`~sbo.models.surrogate.Surrogate` that keeps a per-epoch history (module docstring).

    Attributes
    ----------
    history : list of dict
        One entry per epoch: ``epoch``, ``train_loss`` and ``val_loss`` (mean MAE in
        standardised units; ``val_loss`` is the early-stopping metric), ``val_mae`` and
        ``test_mae`` (per output, physical units; ``test_mae`` None without a test set).
    """

    history: list[dict[str, Any]]

    def fit(
        self,
        X: np.ndarray,
        Y: np.ndarray,
        seed: int,
        *,
        X_test: np.ndarray | None = None,
        Y_test: np.ndarray | None = None,
        init: Surrogate | None = None,
    ) -> RecordingSurrogate:
        """Train as :meth:`Surrogate.fit` does and record every epoch.

        Parameters
        ----------
        X, Y : ndarray, shapes (N, d) and (N, n)
            Training data, physical units, finite, N >= 2.
        seed : int
            Seeds the split, the initialisation and the batch order.
        X_test, Y_test : ndarray, optional
            Held-out data scored every epoch (not used for training or stopping).
        init : Surrogate, optional
            Start from its weights and input/output scaling (its architecture) instead of a
            fresh network: fine-tuning on (X, Y).
        """
        self.history = []
        y_std: list[torch.Tensor] = []  # (set once the fit has fixed the scaling)
        test: list[tuple[torch.Tensor, torch.Tensor]] = []

        def record(epoch: int, net, train_loss: float, val_loss: float, xv, yv) -> None:
            if not y_std:
                y_std.append(torch.from_numpy(np.asarray(self._y_std, dtype=np.float64)))
                if X_test is not None:
                    test.append(self._scaled(np.asarray(X_test, float), np.asarray(Y_test, float)))
            per = torch.mean(torch.abs(net(xv) - yv), dim=0)
            test_mae = None
            if test:
                xt, yt = test[0]
                test_mae = (torch.mean(torch.abs(net(xt) - yt), dim=0) * y_std[0]).tolist()
            self.history.append(
                {
                    "epoch": epoch,
                    "train_loss": train_loss,
                    "val_loss": val_loss,
                    "val_mae": (per * y_std[0]).tolist(),
                    "test_mae": test_mae,
                }
            )

        super().fit(X, Y, seed, init=init, on_epoch=record)
        return self

    def _scaled(self, X: np.ndarray, Y: np.ndarray) -> tuple[torch.Tensor, torch.Tensor]:
        xs = torch.from_numpy((X - self._x_mean) / self._x_std)
        return xs, torch.from_numpy((Y - self._y_mean) / self._y_std)


def fit_surrogate(
    X: np.ndarray, Y: np.ndarray, hyper: HyperParams, train: TrainConfig, seed: int
) -> Surrogate:
    """The product's surrogate fitted on (X, Y) (:meth:`sbo.models.surrogate.Surrogate.fit`)."""
    return Surrogate(hyper, train).fit(X, Y, seed=seed)


def score_predictions(predicted: np.ndarray, actual: np.ndarray) -> dict[str, Any]:
    """Accuracy of predictions (N, n) against actual outputs (N, n), physical units.

    Returns
    -------
    dict
        ``mae`` (per output, physical units), ``nmae`` (MAE / mean absolute deviation of the
        actual outputs around their median), ``total`` (mean of ``nmae``), ``r`` (Pearson
        correlation per output), ``n`` (points).
    """
    P = np.asarray(predicted, dtype=float)
    A = np.asarray(actual, dtype=float)
    mae = np.mean(np.abs(P - A), axis=0)
    mad = np.maximum(np.mean(np.abs(A - np.median(A, axis=0)), axis=0), 1e-12)
    r = [
        float(np.corrcoef(P[:, k], A[:, k])[0, 1])
        if np.std(P[:, k]) > 0 and np.std(A[:, k]) > 0
        else 0.0
        for k in range(A.shape[1])
    ]
    nmae = mae / mad
    return {
        "mae": mae.tolist(),
        "nmae": nmae.tolist(),
        "total": float(nmae.mean()),
        "r": r,
        "n": len(A),
    }
