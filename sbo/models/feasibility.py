"""Feasibility classifier for ``failure_policy = "classifier"``.

A small PyTorch MLP estimates ``p(ok | x)`` from every evaluated input (label 1 for ``ok``, 0 for
any failure), trained full-batch with the binary cross-entropy and Adam. The input search then adds
``weight * -log p(ok | x)`` to the objective, so proposals stay where the simulation succeeds while
the regression surrogate is trained on successful evaluations only (unlike ``"penalty"``, which
puts made-up outputs into the regression and blurs it near the feasibility boundary).
"""

from __future__ import annotations

import numpy as np
import torch

from sbo.models.surrogate import torch_threads

__all__ = ["FeasibilityModel"]


class FeasibilityModel:
    """``logit p(ok | x)`` for physical inputs ``x``.

    Parameters
    ----------
    width : int
        Hidden units (one hidden layer).
    steps : int
        Full-batch Adam steps.
    lr, weight_decay : float
        Adam settings.
    threads : int
        torch threads during training (restored afterwards).
    """

    def __init__(
        self,
        width: int = 32,
        steps: int = 300,
        lr: float = 1e-2,
        weight_decay: float = 1e-4,
        threads: int = 1,
    ) -> None:
        self.width, self.steps, self.lr = width, steps, lr
        self.weight_decay, self.threads = weight_decay, threads
        self.net: torch.nn.Sequential | None = None
        self._mean = self._std = None
        self.train_accuracy = float("nan")

    def fit(self, X: np.ndarray, ok: np.ndarray, seed: int) -> FeasibilityModel:
        """Train on inputs ``X`` (N, d) and boolean labels ``ok`` (N,)."""
        X = np.asarray(X, dtype=np.float64)
        y = np.asarray(ok, dtype=np.float64).reshape(-1, 1)
        self._mean, self._std = X.mean(0), np.maximum(X.std(0), 1e-12)
        xs = torch.from_numpy((X - self._mean) / self._std)
        yt = torch.from_numpy(y)
        with torch_threads(self.threads), torch.random.fork_rng(devices=[]):
            torch.manual_seed(int(seed) % (2**63))
            net = torch.nn.Sequential(
                torch.nn.Linear(X.shape[1], self.width),
                torch.nn.SiLU(),
                torch.nn.Linear(self.width, 1),
            ).double()
            opt = torch.optim.Adam(net.parameters(), lr=self.lr, weight_decay=self.weight_decay)
            lossf = torch.nn.BCEWithLogitsLoss()
            for _ in range(self.steps):
                opt.zero_grad(set_to_none=True)
                loss = lossf(net(xs), yt)
                loss.backward()
                opt.step()
            with torch.no_grad():
                self.train_accuracy = float(((net(xs) > 0).double() == yt).double().mean())
        net.requires_grad_(False)
        self.net = net
        return self

    def logit(self, x: torch.Tensor) -> torch.Tensor:
        """Differentiable ``logit p(ok | x)``, shape (...) for ``x`` (..., d) physical."""
        if self.net is None:
            raise RuntimeError("FeasibilityModel is not trained; call fit() first")
        m = torch.as_tensor(self._mean, dtype=x.dtype)
        s = torch.as_tensor(self._std, dtype=x.dtype)
        return self.net((x - m) / s)[..., 0]

    def penalty(self, x: torch.Tensor) -> torch.Tensor:
        """``-log p(ok | x)`` (>= 0), shape (...)."""
        return torch.nn.functional.softplus(-self.logit(x))

    def probability(self, X: np.ndarray) -> np.ndarray:
        """``p(ok | x)`` for NumPy inputs (N, d) -> (N,)."""
        with torch.no_grad():
            return torch.sigmoid(self.logit(torch.from_numpy(np.atleast_2d(X)))).numpy()
