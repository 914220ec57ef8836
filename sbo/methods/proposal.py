"""One iteration's proposal: training data -> fresh MLP surrogate -> gradient search of its inputs.

The steps of one surrogate iteration ``i`` that do not depend on how the run is driven (Ruff et
al., Algorithm 1, lines 3-5), as functions of the records told so far:

* :func:`training_data`: the initial and surrogate records, ordered by key, with failures excluded
  or given penalty outputs (``failure_policy``);
* :func:`tuned_hyper`: the surrogate's hyper-parameters, tuned by Optuna now and then;
* :func:`feasibility_model`: for policy ``"classifier"``, a classifier of which inputs simulate;
* :func:`search_proposal`: fit the surrogate and search it from Sobol starts.

Every random choice takes its seed from :func:`derive_seed` (root seed, iteration, purpose), so a
resumed run re-derives the same proposals.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from typing import Any

import numpy as np

from sbo.config import LoopConfig
from sbo.models.surrogate import HyperParams, Surrogate
from sbo.models.tuning import tune
from sbo.objective import Objective
from sbo.search.input_search import InputSearch
from sbo.seeds import derive_seed
from sbo.store.keys import LATEST_HYPER, hyper_meta_key
from sbo.store.records import EvaluationRecord

__all__ = [
    "feasibility_model",
    "search_proposal",
    "training_data",
    "tuned_hyper",
    "tuning_iteration",
]

#: sources of the records the surrogate trains on (``screen``: candidates the problem's screen
#: rejected, failures like any other: the penalty policy and the feasibility classifier see them)
TRAINING_SOURCES = ("initial", "surrogate", "screen")


def training_data(
    records: Sequence[EvaluationRecord],
    objective: Objective,
    failure_policy: str,
    d: int,
    n: int,
) -> tuple[np.ndarray, np.ndarray]:
    """Training data (X (N, d), Y (N, n)) from ``records`` (ordered by key).

    Only initial and surrogate records train the surrogate. Failed evaluations are excluded, or
    with ``failure_policy == "penalty"`` get, per output, the outputs of the worst successful
    record (largest ``|y - target| / scale``).
    """
    recs = [r for r in records if r.source in TRAINING_SOURCES]
    ok = [r for r in recs if r.ok]
    X = [r.inputs for r in ok]
    Y = [r.outputs for r in ok]
    if failure_policy == "penalty" and ok:
        Yok = np.asarray(Y, dtype=float)
        t = np.asarray(objective.targets)
        s = np.asarray(objective.scales)
        worst = Yok[np.argmax(np.abs(Yok - t) / s, axis=0), np.arange(Yok.shape[1])]
        X = [r.inputs for r in recs]
        Y = [r.outputs if r.ok else tuple(worst) for r in recs]
    return np.asarray(X, dtype=float).reshape(-1, d), np.asarray(Y, dtype=float).reshape(-1, n)


def feasibility_model(records: Sequence[EvaluationRecord], config: LoopConfig, i: int) -> Any:
    """Feasibility classifier for policy ``"classifier"`` (None if not used or only one class)."""
    if config.failure_policy != "classifier":
        return None
    from sbo.models.feasibility import FeasibilityModel

    recs = [r for r in records if r.source in TRAINING_SOURCES]
    ok = np.array([r.ok for r in recs])
    if ok.all() or not ok.any():
        return None
    X = np.asarray([r.inputs for r in recs], dtype=float)
    model = FeasibilityModel(threads=config.train.threads)
    return model.fit(X, ok, seed=derive_seed(config.seed, i, "feasibility"))


def tuning_iteration(i: int, config: LoopConfig) -> int:
    """The iteration whose Optuna study sets iteration ``i``'s hyper-parameters (0 and every
    ``retune_every``; 0: only iteration 0)."""
    every = config.retune_every
    return 0 if every == 0 else (i // every) * every


def tuned_hyper(
    i: int,
    X: np.ndarray,
    Y: np.ndarray,
    config: LoopConfig,
    get_meta: Callable[[str], Any],
    put_meta: Callable[[str, Any], None],
) -> tuple[HyperParams, float]:
    """Hyper-parameters for iteration ``i`` and the tuning's wall time (0 when not tuned now).

    With ``config.tuning.n_trials == 0`` the configured ``config.hyper``. Otherwise Optuna tunes
    on iteration 0 and every ``retune_every`` iterations (0: only once); each tuning is kept in
    the run's metadata (:func:`sbo.store.keys.hyper_meta_key`, and ``"hyper/latest"``) and reused
    from there, so a resumed run does not tune again.
    """
    if config.tuning.n_trials == 0:
        return config.hyper, 0.0
    t_idx = tuning_iteration(i, config)
    key = hyper_meta_key(t_idx)
    stored = get_meta(key)
    if stored is not None:
        return HyperParams(**stored["hyper"]), 0.0
    res = tune(X, Y, derive_seed(config.seed, t_idx, "tune"), config.tuning, config.train)
    put_meta(key, {"hyper": res.hyper.to_dict(), "value": res.value, "wall_s": res.wall_s})
    put_meta(LATEST_HYPER, res.hyper.to_dict())
    return res.hyper, res.wall_s


def search_proposal(
    i: int,
    X: np.ndarray,
    Y: np.ndarray,
    hyper: HyperParams,
    *,
    records: Sequence[EvaluationRecord],
    config: LoopConfig,
    objective: Objective,
    bounds: np.ndarray,
    tune_s: float = 0.0,
    init: Surrogate | None = None,
    classifier_records: Sequence[EvaluationRecord] | None = None,
    constraints: Any = None,
    accept: Callable[[np.ndarray], bool] | None = None,
) -> tuple[np.ndarray | None, dict[str, Any]]:
    """Fit a fresh surrogate on (X, Y) and search it: iteration ``i``'s proposal and its stats.

    Parameters
    ----------
    i : int
        Iteration (seeds the training and the search).
    X, Y : ndarray, shapes (N, d) and (N, n)
        Training data (:func:`training_data`).
    hyper : HyperParams
        Surrogate hyper-parameters (tuned or configured).
    records : sequence of EvaluationRecord
        Every record of the loop, ordered by key: the search proposes inputs not among them, and
        policy ``"classifier"`` fits its :func:`feasibility_model` on them.
    config : LoopConfig
        Training and search settings, root seed, feasibility weight.
    objective : Objective
        The loss the search minimises.
    bounds : ndarray, shape (d, 2)
        Input box.
    tune_s : float
        Wall time of the hyper-parameter tuning, reported in the stats.
    init : Surrogate, optional
        Fine-tune this trained network on (X, Y) (:meth:`Surrogate.fit`'s ``init``: its
        weights, scaling and architecture; pass its ``hyper`` as ``hyper``) instead of training
        a fresh one.
    classifier_records : sequence of EvaluationRecord, optional
        The records the :func:`feasibility_model` is fitted on (default: ``records``), e.g.
        with a previous run's records added.
    constraints : sbo.search.constraints.Constraints, optional
        Output constraints of the problem in this iteration's mode; the stats then hold
        ``constraint_mode``.
    accept : callable, optional
        ``accept(x) -> bool``: the problem's screen (:meth:`sbo.methods.screening.Screen.acceptor`);
        the proposal is the best-predicted search result it accepts.

    Returns
    -------
    x : ndarray, shape (d,), or None
        The proposal (None when every candidate was already evaluated or rejected).
    stats : dict
        ``predicted_loss`` (None if not finite), ``val_mae``, ``train_s``, ``search_s``,
        ``tune_s``, ``hyper``, ``epochs``, ``n_train``, with ``accept`` also ``screened`` (search
        results it rejected): JSON-serialisable.
    """
    sur = Surrogate(hyper, config.train).fit(
        X, Y, seed=derive_seed(config.seed, i, "train"), init=init
    )
    evaluated = np.asarray([r.inputs for r in records], dtype=float)
    classified = records if classifier_records is None else classifier_records
    feasibility = feasibility_model(classified, config, i)  # fitted after the surrogate
    found = InputSearch(config.search).run(
        sur,
        objective,
        bounds,
        derive_seed(config.seed, i, "search"),
        evaluated,
        feasibility=feasibility,
        feasibility_weight=config.feasibility_weight,
        constraints=constraints,
        accept=accept,
    )
    stats = {
        "predicted_loss": found.loss if math.isfinite(found.loss) else None,
        "val_mae": list(sur.info.val_mae),
        "train_s": sur.info.wall_s,
        "search_s": found.wall_s,
        "tune_s": tune_s,
        "hyper": hyper.to_dict(),
        "epochs": sur.info.epochs,
        "n_train": len(X),
    }
    if constraints is not None:
        stats["constraint_mode"] = constraints.mode
    if accept is not None:
        stats["screened"] = found.n_rejected
    return found.x, stats
