"""Surrogate training for the analyses: the product's training loop with a per-epoch record.

:class:`RecordingSurrogate` is :class:`sbo.surrogate.Surrogate` whose :meth:`~RecordingSurrogate.fit`
runs the same steps with the same seeds (split, initialisation, batch order, early stopping,
best-epoch weights: a test checks the predictions are bit-identical) and also records, every
epoch, the validation MAE of each output in physical units and, when given, the MAE on a
held-out test set. It can also start from a trained surrogate's weights and scaling instead of
a fresh initialisation (fine-tuning, used by the warm-start re-design).

:func:`score_predictions` scores a surrogate on held-out data: MAE per output (physical units), the
MAE normalised by the mean absolute deviation of the test outputs around their median (1 = no
better than predicting a constant), their mean over the outputs (the "total"), and Pearson r.
"""

from __future__ import annotations

import math
import time
from typing import Any

import numpy as np
import torch

from sbo.config import HyperParams, TrainConfig
from sbo.surrogate import FitInfo, Surrogate, _mlp, torch_threads

__all__ = ["RecordingSurrogate", "fit_surrogate", "score_predictions"]


class RecordingSurrogate(Surrogate):
    """A :class:`~sbo.surrogate.Surrogate` that keeps a per-epoch history (module docstring).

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
        X = np.asarray(X, dtype=np.float64)
        Y = np.asarray(Y, dtype=np.float64)
        if X.ndim != 2 or Y.ndim != 2 or len(X) != len(Y) or len(X) < 2:
            raise ValueError(f"fit needs X (N, d), Y (N, n) with N >= 2; got {X.shape}, {Y.shape}")
        if not (np.isfinite(X).all() and np.isfinite(Y).all()):
            raise ValueError("fit needs finite X and Y (exclude failed evaluations first)")
        t0 = time.perf_counter()
        if init is not None:
            self.hyper = init.hyper
            self._x_mean, self._x_std = init._x_mean, init._x_std
            self._y_mean, self._y_std = init._y_mean, init._y_std
        else:
            self._x_mean, self._x_std = X.mean(0), np.maximum(X.std(0), 1e-12)
            self._y_mean, self._y_std = Y.mean(0), np.maximum(Y.std(0), 1e-12)
        cfg = self.train_config
        rng = np.random.default_rng(seed)
        perm = rng.permutation(len(X))
        n_val = min(max(1, int(round(cfg.val_fraction * len(X)))), len(X) - 1)
        val_idx, tr_idx = perm[:n_val], perm[n_val:]
        with torch_threads(cfg.threads):
            net, best, best_epoch, epoch, err = self._train(
                X, Y, tr_idx, val_idx, seed, init, X_test, Y_test
            )
        net.requires_grad_(False)
        self.net = net
        self._scaling = None
        self.info = FitInfo(
            val_mae=tuple(float(e) for e in err),
            val_mae_std=float(best),
            epochs=epoch,
            best_epoch=best_epoch,
            wall_s=time.perf_counter() - t0,
            n_train=len(tr_idx),
            n_val=n_val,
        )
        return self

    def _scaled(self, X: np.ndarray, Y: np.ndarray | None = None) -> tuple[torch.Tensor, ...]:
        xs = torch.from_numpy((X - self._x_mean) / self._x_std)
        if Y is None:
            return (xs,)
        return xs, torch.from_numpy((Y - self._y_mean) / self._y_std)

    def _train(self, X, Y, tr_idx, val_idx, seed, init, X_test, Y_test) -> tuple:
        """The epoch loop of :meth:`Surrogate.fit`, recording each epoch."""
        cfg, hp = self.train_config, self.hyper
        gen = torch.Generator().manual_seed(int(seed) % (2**63))
        with torch.random.fork_rng(devices=[]):
            torch.manual_seed(int(seed) % (2**63))
            net = _mlp(X.shape[1], Y.shape[1], hp).double()
        if init is not None:
            with torch.no_grad():
                for p, q in zip(net.parameters(), init.net.parameters(), strict=True):
                    p.copy_(q)
        xt, yt = self._scaled(X[tr_idx], Y[tr_idx])
        xv, yv = self._scaled(X[val_idx], Y[val_idx])
        test = (
            None
            if X_test is None
            else self._scaled(np.asarray(X_test, float), np.asarray(Y_test, float))
        )
        y_std = torch.from_numpy(np.asarray(self._y_std, dtype=np.float64))
        opt = torch.optim.Adam(net.parameters(), lr=hp.lr, weight_decay=hp.weight_decay)
        best, best_state, best_epoch, epoch = math.inf, None, 0, 0
        n_tr, bs = len(tr_idx), min(hp.batch_size, len(tr_idx))
        self.history = []
        for epoch in range(1, cfg.max_epochs + 1):
            net.train()
            order = torch.randperm(n_tr, generator=gen)
            batch_losses = []
            for start in range(0, n_tr, bs):
                idx = order[start : start + bs]
                opt.zero_grad(set_to_none=True)
                loss = torch.mean(torch.abs(net(xt[idx]) - yt[idx]))
                loss.backward()
                opt.step()
                batch_losses.append(float(loss.detach()))
            net.eval()
            with torch.no_grad():
                per = torch.mean(torch.abs(net(xv) - yv), dim=0)
                val = float(torch.mean(torch.abs(net(xv) - yv)))
                test_mae = None
                if test is not None:
                    test_mae = (
                        torch.mean(torch.abs(net(test[0]) - test[1]), dim=0) * y_std
                    ).tolist()
            self.history.append(
                {
                    "epoch": epoch,
                    "train_loss": float(np.mean(batch_losses)),
                    "val_loss": val,
                    "val_mae": (per * y_std).tolist(),
                    "test_mae": test_mae,
                }
            )
            if val < best - 1e-12:
                best, best_epoch = val, epoch
                best_state = [p.detach().clone() for p in net.parameters()]
            elif epoch - best_epoch >= cfg.patience:
                break
        if best_state is not None:
            with torch.no_grad():
                for p, b in zip(net.parameters(), best_state, strict=True):
                    p.copy_(b)
        with torch.no_grad():
            err = torch.mean(torch.abs(net(xv) - yv), dim=0).numpy() * self._y_std
        return net, best, best_epoch, epoch, err


def fit_surrogate(
    X: np.ndarray, Y: np.ndarray, hyper: HyperParams, train: TrainConfig, seed: int
) -> Surrogate:
    """The product's surrogate fitted on (X, Y) (:meth:`sbo.surrogate.Surrogate.fit`)."""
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
