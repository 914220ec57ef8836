"""Analysis ``sensitivity`` (paper Fig. 5): which i-loads matter, two ways.

* **Leave one input out** (the paper's method): the product's network is trained without input
  ``j`` (``repeats`` seeds) on the first ``sensitivity_n`` successful design flights; the rise of
  its held-out normalised loss (mean over outputs of MAE / mean absolute deviation) over the
  all-input network ranks the inputs.
* **Model-free**, on the twin flights themselves (every successful design and test flight): the
  first-order variance-based index of each input for each output, estimated by binning the input
  into ``bins`` equal-count bins (``Var(E[y | bin]) / Var(y)``, corrected for the part a bin mean
  shows by chance), averaged over the outputs; plus Spearman's rank correlation per output. The
  same binned index of the flight's success (ok = 1) says which inputs decide feasibility.

On a Sobol design the inputs are nearly independent, so both measure how much of the output
variation an input explains; leave-one-out counts interactions too (a total effect), the binned
index only the input's own (first-order) effect.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from scipy.stats import spearmanr

from sbo.landing.studies.context import Study
from sbo.landing.studies.shared import datasets, product_hyper
from sbo.landing.studies.training import fit_surrogate, score_predictions
from sbo.seeds import derive_seed

__all__ = ["binned_index", "run_sensitivity"]


def binned_index(x: np.ndarray, y: np.ndarray, bins: int) -> float:
    """First-order variance-based index of ``y`` on ``x`` from equal-count bins of ``x``.

    ``eta^2 = Var(E[y | bin]) / Var(y)``, corrected for its expectation ``(B - 1) / (N - 1)``
    when ``y`` does not depend on ``x``, clipped to [0, 1].
    """
    x, y = np.asarray(x, float), np.asarray(y, float)
    n = len(x)
    if n < 2 * bins or np.var(y) == 0:
        return 0.0
    order = np.argsort(x, kind="stable")
    groups = np.array_split(y[order], bins)
    means = np.array([g.mean() for g in groups])
    sizes = np.array([len(g) for g in groups])
    eta2 = float(np.sum(sizes * (means - y.mean()) ** 2) / (n * np.var(y)))
    chance = (bins - 1) / (n - 1)
    return float(np.clip((eta2 - chance) / (1.0 - chance), 0.0, 1.0))


def _loo(study: Study) -> tuple[list[dict[str, Any]], float, float, int]:
    from tqdm.auto import tqdm

    cfg, loop = study.config, study.loop_config()
    design, test = datasets(study)
    X, Y, _ = design.first_ok(cfg.sensitivity_n)
    Xt, Yt = test.successful()
    hyper = product_hyper(study)
    names = study.names
    outputs = study.problems.still.output_names
    d = len(names)
    bar = tqdm(total=(d + 1) * cfg.repeats, desc="leave one out", disable=not study.progress)

    def score(keep: list[int], r: int, tag: str) -> dict[str, Any]:
        seed = derive_seed(cfg.seed, r, f"sensitivity/{tag}")
        sur = fit_surrogate(X[:, keep], Y, hyper, loop.train, seed)
        bar.update(1)
        return score_predictions(sur.predict(Xt[:, keep]), Yt)

    base = [score(list(range(d)), r, "all") for r in range(cfg.repeats)]
    base_total = np.array([m["total"] for m in base])
    base_nmae = np.mean([m["nmae"] for m in base], axis=0)
    rows = []
    for j, name in enumerate(names):
        keep = [k for k in range(d) if k != j]
        ms = [score(keep, r, name) for r in range(cfg.repeats)]
        totals = np.array([m["total"] for m in ms])
        rows.append(
            {
                "input": name,
                "loo_total": float(totals.mean()),
                "loo_increase": float(totals.mean() - base_total.mean()),
                "loo_increase_std": float(np.sqrt(totals.var() + base_total.var())),
            }
        )
        rise = np.mean([m["nmae"] for m in ms], axis=0) - base_nmae
        rows[-1].update({f"loo_increase_{o}": float(v) for o, v in zip(outputs, rise, strict=True)})
    bar.close()
    return rows, float(base_total.mean()), float(base_total.std()), len(X)


def _model_free(study: Study) -> tuple[dict[str, list[float]], dict[str, list[float]], list[float]]:
    design, test = datasets(study)
    bins = study.config.bins
    Xd, Yd = design.successful()
    Xs, Ys = test.successful()
    X, Y = np.vstack([Xd, Xs]), np.vstack([Yd, Ys])
    eta, rho = {}, {}
    for j, name in enumerate(study.names):
        eta[name] = [binned_index(X[:, j], Y[:, k], bins) for k in range(Y.shape[1])]
        rho[name] = [float(spearmanr(X[:, j], Y[:, k]).statistic) for k in range(Y.shape[1])]
    ok = design.ok.astype(float)
    feas = [binned_index(design.X[:, j], ok, bins) for j in range(len(study.names))]
    return eta, rho, feas


def _ranking(scores: dict[str, float]) -> list[str]:
    return [k for k, _ in sorted(scores.items(), key=lambda kv: (-kv[1], kv[0]))]


def run_sensitivity(study: Study) -> dict[str, Any]:
    """Analysis ``sensitivity``: both rankings, where they agree, and the feasibility index."""
    from sbo.landing.studies.plots_model import plot_sensitivity

    rows, base, base_std, n_train = _loo(study)
    eta, rho, feas = _model_free(study)
    names = study.names
    outputs = study.problems.still.output_names
    loo_rank = _ranking({r["input"]: r["loo_increase"] for r in rows})
    mf_score = {n: float(np.mean(eta[n])) for n in names}
    mf_rank = _ranking(mf_score)
    for r in rows:
        n = r["input"]
        r.update(
            {
                "loo_rank": loo_rank.index(n) + 1,
                "binned_index": mf_score[n],
                "binned_rank": mf_rank.index(n) + 1,
                "feasibility_index": feas[names.index(n)],
                **{f"binned_index_{o}": v for o, v in zip(outputs, eta[n], strict=True)},
                **{f"spearman_{o}": v for o, v in zip(outputs, rho[n], strict=True)},
            }
        )
    agreement = float(
        spearmanr([r["loo_rank"] for r in rows], [r["binned_rank"] for r in rows]).statistic
    )
    data = {
        "outputs": list(study.problems.still.output_names),
        "n_train": n_train,
        "base_total": base,
        "base_total_std": base_std,
        "inputs": rows,
        "ranking": loo_rank,
        "model_free_ranking": mf_rank,
        "feasibility_ranking": _ranking(dict(zip(names, feas, strict=True))),
        "rank_correlation": agreement,
        "top2_common": sorted(set(loo_rank[:2]) & set(mf_rank[:2])),
        "top3_common": sorted(set(loo_rank[:3]) & set(mf_rank[:3])),
        "csv": {"": rows},
    }
    plot_sensitivity(data, study.figure("sensitivity"))
    return data
