"""The paper's method (Ruff et al., Algorithm 1): a fresh MLP surrogate every iteration, searched
by gradient descent from many Sobol start vectors; the best candidate is flown.

Every iteration ``i``: train a fresh MLP surrogate on the dataset (initial + surrogate points,
ordered by key), tuned by Optuna on iteration 0 and every ``retune_every`` iterations; search the
surrogate from ``starts`` Sobol start vectors by SGD with momentum; query the simulation at the
best new candidate (key ``"iter/<i>"``). Tuned hyper-parameters are kept in the store's metadata,
so a resumed run re-derives the same decisions. The steps of one proposal (training data,
tuning, surrogate, search) are :mod:`sbo.methods.proposal`; ask/tell, the initial design, the
stopping rules, the run and its result are the framework's (:mod:`sbo.methods.loop`).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from sbo.methods.constrained import loop_constraints
from sbo.methods.loop import MethodLoop
from sbo.methods.proposal import search_proposal, training_data, tuned_hyper

__all__ = ["Loop"]


class Loop(MethodLoop):
    """The surrogate method (``--method surrogate``, ``sbo.Loop``): see the module docstring.

    Parameters are :class:`~sbo.methods.loop.MethodLoop`'s.
    """

    method = "surrogate"

    def dataset(self) -> tuple[np.ndarray, np.ndarray]:
        """Training data (X (N, d), Y (N, n)): initial and surrogate points ordered by key.

        Failed evaluations are excluded or given penalty outputs (``config.failure_policy``).
        """
        d, n = len(self.bounds), len(self.problem.output_names)
        return training_data(self.records, self.objective, self.config.failure_policy, d, n)

    def propose(self, i: int) -> tuple[np.ndarray | None, dict[str, Any]]:
        """Train a fresh surrogate and search it; the proposal for iteration ``i`` and its stats."""
        cfg = self.config
        X, Y = self.dataset()
        if len(X) < 2:
            return None, {"error": "fewer than 2 successful evaluations to train on"}
        hyper, tune_s = tuned_hyper(i, X, Y, cfg, self._get_meta, self._put_meta)
        return search_proposal(
            i,
            X,
            Y,
            hyper,
            records=self.records,
            config=cfg,
            objective=self.objective,
            bounds=self.bounds,
            tune_s=tune_s,
            constraints=loop_constraints(self),
        )
