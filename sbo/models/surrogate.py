"""Neural-network surrogate: a PyTorch MLP from standardised inputs to standardised outputs.

Trained with the mean absolute error (L1) and Adam on mini-batches, with a validation split and
early stopping on the validation MAE (the best epoch's weights are kept). Training is
deterministic for a given seed and thread count; the torch thread count is set for the duration of
:meth:`Surrogate.fit` only and restored afterwards, so using a surrogate leaves no global state.
"""

from __future__ import annotations

import contextlib
import math
import time
from collections.abc import Callable, Iterator
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import torch

from sbo.config import HyperParams, TrainConfig

__all__ = ["HyperParams", "Surrogate", "TrainConfig", "torch_threads"]


@contextlib.contextmanager
def torch_threads(n: int) -> Iterator[None]:
    """Set ``torch.set_num_threads(n)`` inside the block and restore the previous value."""
    old = torch.get_num_threads()
    if n != old:
        torch.set_num_threads(n)
    try:
        yield
    finally:
        if torch.get_num_threads() != old:
            torch.set_num_threads(old)


def _mlp(d_in: int, d_out: int, hyper: HyperParams) -> torch.nn.Sequential:
    layers: list[torch.nn.Module] = []
    width_in = d_in
    for _ in range(hyper.n_layers):
        layers += [torch.nn.Linear(width_in, hyper.width), torch.nn.SiLU()]
        width_in = hyper.width
    layers.append(torch.nn.Linear(width_in, d_out))
    return torch.nn.Sequential(*layers)


@dataclass(frozen=True)
class FitInfo:
    """What one :meth:`Surrogate.fit` did.

    Attributes
    ----------
    val_mae : tuple of float, length n
        Validation MAE of each output at the kept epoch, physical units.
    val_mae_std : float
        Mean validation MAE over outputs in standardised units (the early-stopping metric).
    epochs : int
        Epochs run; ``best_epoch`` is the one kept.
    wall_s : float
        Training wall time, s.
    """

    val_mae: tuple[float, ...] = ()
    val_mae_std: float = math.inf
    epochs: int = 0
    best_epoch: int = 0
    wall_s: float = 0.0
    n_train: int = 0
    n_val: int = 0
    extra: dict[str, Any] = field(default_factory=dict)


#: ``on_epoch(epoch, net, train_loss, val_loss, xv, yv)`` of :meth:`Surrogate.fit`
EpochCallback = Callable[[int, torch.nn.Module, float, float, torch.Tensor, torch.Tensor], None]


class Surrogate:
    """MLP surrogate ``y_hat = f_hat(x)`` for a black-box simulation.

    Parameters
    ----------
    hyper : HyperParams
        Architecture and optimiser settings.
    train : TrainConfig
        Training loop settings.

    Notes
    -----
    After :meth:`fit`, :meth:`predict` maps NumPy inputs (N, d) in physical units to outputs
    (N, n) in physical units and :meth:`forward` does the same for torch tensors with autograd,
    which is what :class:`sbo.InputSearch` differentiates.
    """

    def __init__(self, hyper: HyperParams | None = None, train: TrainConfig | None = None) -> None:
        self.hyper = hyper or HyperParams()
        self.train_config = train or TrainConfig()
        self.net: torch.nn.Sequential | None = None
        self.info = FitInfo()
        self._x_mean = self._x_std = self._y_mean = self._y_std = None
        self._scaling: tuple[torch.Tensor, ...] | None = None

    # --------------------------------------------------------------- training
    def fit(
        self,
        X: np.ndarray,
        Y: np.ndarray,
        seed: int,
        *,
        init: Surrogate | None = None,
        on_epoch: EpochCallback | None = None,
    ) -> Surrogate:
        """Train a fresh network (new random initialisation from ``seed``) on (X, Y).

        Parameters
        ----------
        X : ndarray, shape (N, d)
            Inputs, physical units. N >= 2.
        Y : ndarray, shape (N, n)
            Outputs, physical units, finite.
        seed : int
            Seeds the split, the initialisation and the batch order.
        init : Surrogate, optional
            Start from its weights and input/output scaling (and its architecture) instead of
            a fresh network: fine-tuning on (X, Y). The split and batch order still follow
            ``seed``.
        on_epoch : callable, optional
            Called after every epoch's validation as ``on_epoch(epoch, net, train_loss,
            val_loss, xv, yv)`` (mean batch MAE and validation MAE in standardised units, the
            standardised validation tensors); it must not change ``net``. Training is the
            same with or without it.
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
        cfg, hp = self.train_config, self.hyper
        xs = (X - self._x_mean) / self._x_std
        ys = (Y - self._y_mean) / self._y_std
        rng = np.random.default_rng(seed)
        perm = rng.permutation(len(X))
        n_val = min(max(1, int(round(cfg.val_fraction * len(X)))), len(X) - 1)
        val_idx, tr_idx = perm[:n_val], perm[n_val:]
        with torch_threads(cfg.threads):
            gen = torch.Generator().manual_seed(int(seed) % (2**63))
            with torch.random.fork_rng(devices=[]):
                torch.manual_seed(int(seed) % (2**63))
                net = _mlp(X.shape[1], Y.shape[1], hp).double()
            if init is not None:
                with torch.no_grad():
                    for p, q in zip(net.parameters(), init.net.parameters(), strict=True):
                        p.copy_(q)
            xt, yt = torch.from_numpy(xs[tr_idx]), torch.from_numpy(ys[tr_idx])
            xv, yv = torch.from_numpy(xs[val_idx]), torch.from_numpy(ys[val_idx])
            best, best_epoch, epoch = self._epochs(net, (xt, yt), (xv, yv), gen, on_epoch)
            with torch.no_grad():
                err = torch.mean(torch.abs(net(xv) - yv), dim=0).numpy() * self._y_std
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

    def _epochs(
        self, net: torch.nn.Module, train: tuple, val: tuple, gen: torch.Generator, on_epoch
    ) -> tuple[float, int, int]:
        """Adam epochs with early stopping; leaves the best epoch's weights in ``net``.

        Returns (best validation MAE in standardised units, best epoch, epochs run).
        """
        cfg, hp = self.train_config, self.hyper
        (xt, yt), (xv, yv) = train, val
        opt = torch.optim.Adam(net.parameters(), lr=hp.lr, weight_decay=hp.weight_decay)
        best, best_state, best_epoch, epoch = math.inf, None, 0, 0
        n_tr, bs = len(xt), min(hp.batch_size, len(xt))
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
                if on_epoch is not None:
                    batch_losses.append(float(loss.detach()))
            net.eval()
            with torch.no_grad():
                val_mae = float(torch.mean(torch.abs(net(xv) - yv)))
                if on_epoch is not None:
                    on_epoch(epoch, net, float(np.mean(batch_losses)), val_mae, xv, yv)
            if val_mae < best - 1e-12:
                best, best_epoch = val_mae, epoch
                best_state = [p.detach().clone() for p in net.parameters()]
            elif epoch - best_epoch >= cfg.patience:
                break
        if best_state is not None:
            with torch.no_grad():
                for p, b in zip(net.parameters(), best_state, strict=True):
                    p.copy_(b)
        return best, best_epoch, epoch

    # ------------------------------------------------------------ prediction
    def _check(self) -> torch.nn.Sequential:
        if self.net is None:
            raise RuntimeError("Surrogate is not trained; call fit() first")
        return self.net

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        """Differentiable prediction: ``x`` (..., d) physical -> (..., n) physical (float64)."""
        net = self._check()
        if self._scaling is None or self._scaling[0].dtype != x.dtype:
            self._scaling = tuple(
                torch.as_tensor(a, dtype=x.dtype)
                for a in (self._x_mean, self._x_std, self._y_mean, self._y_std)
            )
        xm, xsd, ym, ysd = self._scaling
        return net((x - xm) / xsd) * ysd + ym

    def predict(self, X: np.ndarray) -> np.ndarray:
        """Prediction for NumPy inputs, shape (N, d) -> (N, n) (or (d,) -> (n,))."""
        X = np.asarray(X, dtype=np.float64)
        with torch.no_grad():
            out = self.forward(torch.from_numpy(np.atleast_2d(X))).numpy()
        return out[0] if X.ndim == 1 else out
