"""A batched ensemble of K small MLPs: one stacked model, a mean and a spread per output.

The K members share one architecture and are trained together as one model: every layer holds
stacked weights of shape (K, fan_in, fan_out) and applies them with one batched matrix product
(:func:`torch.baddbmm`), so one Adam step trains all K members at the cost of one larger step
(not K sequential fits). The members differ in their random initialisation and, with
``bootstrap``, in the weights of the training points (one multinomial resample of the N points
per member), which is what makes their disagreement a measure of epistemic uncertainty: they agree
where there is data and drift apart away from it.

Inputs are mapped to z in [-1, 1] by the problem's box (not by the data, so an input means the
same for every fit) and, by default, fed as (z, z**2); outputs are standardised by the training
data. Training is full-batch Adam on the
mean squared error for a fixed number of epochs (no validation split: every point trains). A fit
is deterministic for a given seed and thread count (the torch thread count is set for the fit and
restored afterwards).
"""

from __future__ import annotations

import math
import time
from dataclasses import asdict, dataclass

import numpy as np
import torch

from sbo.config import ConfigError
from sbo.models.surrogate import torch_threads

__all__ = ["FEATURES", "Ensemble", "EnsembleConfig", "EnsembleFit"]

#: Input features of the networks: the scaled inputs z in [-1, 1], or z and z**2.
FEATURES: tuple[str, ...] = ("linear", "quadratic")


def _check(name: str, value: float, lo: float, hi: float) -> None:
    if not (lo <= value <= hi):
        raise ConfigError(f"method.{name} must be in [{lo:g}, {hi:g}], got {value!r}")


@dataclass(frozen=True)
class EnsembleConfig:
    """Settings of the ensemble (``[method]`` options of the ``ensemble`` method).

    Attributes
    ----------
    members : int
        Number of networks K (2..64).
    width : int
        Hidden units per layer.
    n_layers : int
        Hidden layers (SiLU).
    epochs : int
        Full-batch Adam steps.
    lr : float
        Adam learning rate.
    weight_decay : float
        L2 weight decay (Adam).
    bootstrap : bool
        Resample the training points per member (multinomial counts as loss weights).
    threads : int
        torch threads during training and prediction calls made through :meth:`Ensemble.fit`.
    features : str
        Network inputs (:data:`FEATURES`): ``"quadratic"`` feeds the scaled inputs and their
        squares (a response-surface bias: a bowl or a ridge extrapolates as one), ``"linear"``
        the scaled inputs only.

    The defaults are the measured choice of docs/ensemble.md ("Defaults").
    """

    members: int = 8
    width: int = 32
    n_layers: int = 2
    epochs: int = 200
    lr: float = 1e-2
    weight_decay: float = 1e-4
    bootstrap: bool = True
    threads: int = 1
    features: str = "quadratic"

    def __post_init__(self) -> None:
        if self.features not in FEATURES:
            raise ConfigError(f"method.features must be one of {FEATURES}, got {self.features!r}")
        _check("members", self.members, 2, 64)
        _check("width", self.width, 1, 1024)
        _check("n_layers", self.n_layers, 1, 6)
        _check("epochs", self.epochs, 1, 100_000)
        _check("lr", self.lr, 1e-6, 1.0)
        _check("weight_decay", self.weight_decay, 0.0, 1.0)
        _check("threads", self.threads, 1, 256)

    def to_dict(self) -> dict:
        return asdict(self)


@dataclass(frozen=True)
class EnsembleFit:
    """What one :meth:`Ensemble.fit` did.

    Attributes
    ----------
    train_mse : float
        Final mean squared error over members and points, standardised outputs.
    n_train : int
        Training points N.
    wall_s : float
        Training wall time, s.
    """

    train_mse: float = math.nan
    n_train: int = 0
    wall_s: float = 0.0


class Ensemble:
    """K MLPs ``x -> y`` trained together (see module docstring).

    Parameters
    ----------
    config : EnsembleConfig
        Architecture and training settings.
    bounds : ndarray, shape (d, 2)
        Input box, physical units (maps the inputs to [-1, 1]).
    """

    def __init__(self, config: EnsembleConfig, bounds: np.ndarray) -> None:
        self.config = config
        self.bounds = np.asarray(bounds, dtype=float)
        self.layers: list[tuple[torch.Tensor, torch.Tensor]] = []
        self.info = EnsembleFit()
        self._y_mean = self._y_std = None
        self._counts: np.ndarray | None = None

    @property
    def members(self) -> int:
        return self.config.members

    def _init(self, d: int, n: int, gen: torch.Generator) -> None:
        cfg, K = self.config, self.config.members
        sizes = [d] + [cfg.width] * cfg.n_layers + [n]
        self.layers = []
        for fan_in, fan_out in zip(sizes[:-1], sizes[1:], strict=True):
            bound = 1.0 / math.sqrt(fan_in)  # torch.nn.Linear's default initialisation
            w = (torch.rand(K, fan_in, fan_out, generator=gen, dtype=torch.float64) * 2 - 1) * bound
            b = (torch.rand(K, 1, fan_out, generator=gen, dtype=torch.float64) * 2 - 1) * bound
            self.layers.append((w.requires_grad_(True), b.requires_grad_(True)))

    def _net(self, z: torch.Tensor) -> torch.Tensor:
        """(K, M, d) standardised inputs -> (K, M, n) standardised outputs."""
        h = z
        last = len(self.layers) - 1
        for j, (w, b) in enumerate(self.layers):
            h = torch.baddbmm(b, h, w)
            if j < last:
                h = torch.nn.functional.silu(h)
        return h

    def _z(self, x: torch.Tensor) -> torch.Tensor:
        lo = torch.as_tensor(self.bounds[:, 0], dtype=x.dtype)
        width = torch.as_tensor(self.bounds[:, 1] - self.bounds[:, 0], dtype=x.dtype)
        z = 2.0 * (x - lo) / width - 1.0
        return torch.cat([z, z * z], dim=-1) if self.config.features == "quadratic" else z

    # --------------------------------------------------------------- training
    def fit(self, X: np.ndarray, Y: np.ndarray, seed: int) -> Ensemble:
        """Train K fresh members (initialisation and bootstrap from ``seed``) on (X, Y).

        Parameters
        ----------
        X : ndarray, shape (N, d)
            Inputs, physical units, N >= 2.
        Y : ndarray, shape (N, n)
            Outputs, physical units, finite (successful evaluations only).
        seed : int
            Seeds the initialisation and the bootstrap.
        """
        X = np.asarray(X, dtype=np.float64)
        Y = np.asarray(Y, dtype=np.float64)
        if X.ndim != 2 or Y.ndim != 2 or len(X) != len(Y) or len(X) < 2:
            raise ValueError(f"fit needs X (N, d), Y (N, n) with N >= 2; got {X.shape}, {Y.shape}")
        if X.shape[1] != len(self.bounds) or not (np.isfinite(X).all() and np.isfinite(Y).all()):
            raise ValueError("fit needs finite X with one column per input and finite Y")
        t0 = time.perf_counter()
        cfg, K, N = self.config, self.config.members, len(X)
        self._y_mean, self._y_std = Y.mean(0), np.maximum(Y.std(0), 1e-12)
        rng = np.random.default_rng(seed)
        if cfg.bootstrap:
            counts = rng.multinomial(N, np.full(N, 1.0 / N), size=K).astype(np.float64)
        else:
            counts = np.ones((K, N))
        self._counts = counts
        weight = torch.from_numpy(counts / counts.sum(axis=1, keepdims=True))[:, :, None]
        with torch_threads(cfg.threads):
            gen = torch.Generator().manual_seed(int(rng.integers(2**62)))
            z0 = self._z(torch.from_numpy(X))
            self._init(z0.shape[1], Y.shape[1], gen)
            z = z0.expand(K, N, z0.shape[1])
            y = torch.from_numpy((Y - self._y_mean) / self._y_std)
            params = [p for layer in self.layers for p in layer]
            opt = torch.optim.Adam(params, lr=cfg.lr, weight_decay=cfg.weight_decay)
            for _ in range(cfg.epochs):
                opt.zero_grad(set_to_none=True)
                err = (self._net(z) - y) ** 2  # (K, N, n)
                loss = (weight * err.mean(dim=2, keepdim=True)).sum() / K
                loss.backward()
                opt.step()
            with torch.no_grad():
                mse = float(((self._net(z) - y) ** 2).mean())
        for w, b in self.layers:
            w.requires_grad_(False)
            b.requires_grad_(False)
        self.info = EnsembleFit(train_mse=mse, n_train=N, wall_s=time.perf_counter() - t0)
        return self

    # ------------------------------------------------------------ prediction
    def forward(self, x: torch.Tensor) -> torch.Tensor:
        """Differentiable member predictions: ``x`` (..., d) physical -> (K, ..., n) physical."""
        if not self.layers:
            raise RuntimeError("Ensemble is not trained; call fit() first")
        shape = x.shape[:-1]
        z = self._z(x.reshape(-1, x.shape[-1]).to(torch.float64))
        out = self._net(z.expand(self.members, *z.shape))
        ym = torch.as_tensor(self._y_mean, dtype=out.dtype)
        ys = torch.as_tensor(self._y_std, dtype=out.dtype)
        return (out * ys + ym).reshape(self.members, *shape, out.shape[-1])

    def predict_members(self, X: np.ndarray) -> np.ndarray:
        """Member predictions for NumPy inputs (N, d) -> (K, N, n), physical units."""
        with torch.no_grad(), torch_threads(self.config.threads):
            return self.forward(torch.from_numpy(np.atleast_2d(np.asarray(X, float)))).numpy()

    def predict(self, X: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Mean and spread (population standard deviation over members), each (N, n)."""
        members = self.predict_members(X)
        return members.mean(axis=0), members.std(axis=0)

    def oob_error(self, X: np.ndarray, Y: np.ndarray) -> float:
        """Out-of-bag error of the last :meth:`fit` on its own data (X, Y), standardised.

        Every training point is predicted by the mean of the members whose bootstrap sample
        left it out (about 37 % of them); the error is the mean over points and outputs of
        ``|prediction - y| / std(y)`` (std over the training data): a held-out error that costs
        no extra fit. Points that every member drew are skipped.

        Returns
        -------
        float
            The standardised out-of-bag MAE; ``inf`` when no point is out of bag (e.g.
            ``bootstrap = False``).
        """
        if self._counts is None or len(self._counts[0]) != len(X):
            raise ValueError("oob_error needs the (X, Y) of the last fit()")
        out = self._counts == 0  # (K, N): member k did not see point i
        seen_by_all = ~out.any(axis=0)
        if seen_by_all.all():
            return math.inf
        P = self.predict_members(X)  # (K, N, n)
        w = out[:, :, None].astype(float)
        with np.errstate(invalid="ignore", divide="ignore"):
            pred = (P * w).sum(axis=0) / w.sum(axis=0)
        err = np.abs(pred - np.asarray(Y, float)) / self._y_std
        return float(err[~seen_by_all].mean())
