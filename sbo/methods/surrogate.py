"""The paper's method (Ruff et al., Algorithm 1): a fresh MLP surrogate every iteration, searched
by gradient descent from many Sobol start vectors; the best candidate is flown.

Every iteration ``i``: train a fresh MLP surrogate on the dataset (initial + surrogate points,
ordered by key), tuned by Optuna on iteration 0 and every ``retune_every`` iterations; search the
surrogate from ``starts`` Sobol start vectors by SGD with momentum; query the simulation at the
best new candidate (key ``"iter/<i>"``); with a problem screen, the best-predicted candidate that
passes it (:mod:`sbo.methods.screening`, "A ranked search"). Tuned hyper-parameters are kept in the store's metadata,
so a resumed run re-derives the same decisions. The steps of one proposal (training data,
tuning, surrogate, search) are :mod:`sbo.methods.proposal`; ask/tell, the initial design, the
stopping rules, the run and its result are the framework's (:mod:`sbo.methods.loop`).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from sbo.methods.constrained import loop_constraints
from sbo.methods.loop import MethodLoop
from sbo.methods.proposal import search_proposal, training_data, tuned_hyper, tuning_iteration
from sbo.store.keys import hyper_meta_key, is_screen_key, screen_parent

__all__ = ["Loop"]


class Loop(MethodLoop):
    """The surrogate method (``--method surrogate``, ``sbo.Loop``): see the module docstring.

    Parameters are :class:`~sbo.methods.loop.MethodLoop`'s.
    """

    method = "surrogate"

    def dataset(self, records: list | None = None) -> tuple[np.ndarray, np.ndarray]:
        """Training data (X (N, d), Y (N, n)): initial and surrogate points ordered by key.

        Failed evaluations are excluded or given penalty outputs (``config.failure_policy``).
        ``records``: those to train on (default: every record of the run).
        """
        d, n = len(self.bounds), len(self.problem.output_names)
        recs = self.records if records is None else records
        return training_data(recs, self.objective, self.config.failure_policy, d, n)

    def async_dependencies(self, i: int) -> tuple[int, ...]:
        """The query whose proposal tunes the hyper-parameters query ``i`` trains with (when
        tuning is on and that is an earlier query): ``--async`` waits for its tuning."""
        if self.config.tuning.n_trials == 0:
            return ()
        t = tuning_iteration(i, self.config)
        return (t,) if t < i else ()

    def lane_meta_keys(self, i: int) -> list[str]:
        keys = super().lane_meta_keys(i)
        if self.config.tuning.n_trials:
            keys.append(hyper_meta_key(tuning_iteration(i, self.config)))
        return keys

    def propose(self, i: int) -> tuple[np.ndarray | None, dict[str, Any]]:
        """Train a fresh surrogate and search it; the proposal for iteration ``i`` and its stats.

        With a problem screen the proposal is the best search result that passes it; when none
        does, the surrogate is trained again with the rejected ones, up to
        :data:`~sbo.methods.screening.MAX_SEARCHES` searches (then ``{"stop": reason}``).
        """
        key = self.query_key(i)
        accept = self._screen.acceptor(key, i)
        while True:
            x, stats = self._search(i, self._screen.visible(self.records, [key]), accept)
            if x is not None or not stats.get("screened"):
                if accept is not None:  # the results every search of the query rejected
                    mine = (k for k in self._records if is_screen_key(k))
                    stats["screened"] = sum(screen_parent(k) == key for k in mine)
                return x, stats
            stop = self._screen.exhausted([key])
            if stop is not None:
                return None, {"stop": stop}

    def _search(self, i: int, seen: list, accept: Any) -> tuple[np.ndarray | None, dict[str, Any]]:
        """One training and search on the records ``seen``, excluding every stored input."""
        cfg = self.config
        X, Y = self.dataset(seen)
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
            classifier_records=seen,
            accept=accept,
        )
