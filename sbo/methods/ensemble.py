"""The ``ensemble`` method: K-member MLP ensemble, acquisition on the objective, trust region, batches.

Every iteration ``b`` (a batch of q queries, keys ``ensemble/q<q>/%06d``, :func:`sbo.store.keys.ensemble_key`;
query ``j`` belongs to iteration ``j // q``):

1. train a fresh :class:`~sbo.models.ensemble.Ensemble` on the successful records of the initial data
   and of iterations ``< b`` (failures never enter the regression), and, when some evaluations
   failed, the product's feasibility classifier (:func:`sbo.methods.proposal.feasibility_model`, policy
   ``"classifier"``) on all of them;
2. replay the trust region (:mod:`sbo.search.trust_region`) over the losses of iterations ``< b`` and
   centre it on the best point;
3. minimise the acquisition (:mod:`sbo.search.acquisition`; default ensemble Thompson sampling: every
   start minimises the loss of one randomly drawn member; ``"lcb"``: ``mean - kappa * std`` of
   the members' losses) plus ``feasibility_weight * -log p(ok | x)`` from ``starts`` points
   (Sobol in the region and the best point) by projected Adam inside the region;
4. pick q local minima greedily (Thompson: slot j among the starts of its own member), at least
   ``separation * length`` (max-norm, unit coordinates) from each other and from every evaluated
   point, filling up with the region's Sobol points when fewer qualify, and ask for the q queries
   together (the evaluator runs them in parallel).

Resume: the proposal of iteration ``b`` is a function of the records of the initial data and of
iterations ``< b`` only (and of seeds derived from (seed, b, purpose)), so a run killed with a
batch in flight re-proposes the same batch, checks that the stored part of it is what it
proposes (else :class:`RuntimeError`: the store was written with other settings) and asks only
for the rest. docs/ensemble.md has the defaults and the measurements behind them.
"""

from __future__ import annotations

import dataclasses
import math
import time
from typing import Any

import numpy as np
import torch

from sbo.evaluators import Task
from sbo.methods.constrained import loop_constraints
from sbo.methods.ensemble_options import INITIAL_RULES, EnsembleOptions
from sbo.methods.loop import MethodLoop
from sbo.methods.proposal import feasibility_model
from sbo.methods.stopping import no_proposal_reason, stop_before
from sbo.models.ensemble import Ensemble
from sbo.models.surrogate import torch_threads
from sbo.result import IterationStats, Result, iteration_stats
from sbo.search.acquisition import Acquisition, member_losses, minimise, select_batch
from sbo.search.input_search import sobol
from sbo.search.trust_region import TrustRegionState, region, replay
from sbo.seeds import derive_seed
from sbo.store.keys import (
    NOMINAL,
    SCREEN,
    ensemble_prefix,
    initial_index,
    initial_key,
    is_initial_data,
)

__all__ = ["INITIAL_RULES", "EnsembleMethod", "EnsembleOptions"]


class EnsembleMethod(MethodLoop):
    """The loop with the ensemble's batch proposals (see module docstring).

    Parameters
    ----------
    problem, objective, config, store, evaluator, progress
        As for :class:`sbo.Loop`: ``config`` gives the initial design, seed, iteration budget
        (``max_iterations`` batches), stops, ``failure_policy`` (``"classifier"``, the default,
        or ``"exclude"``: no feasibility model) and ``feasibility_weight``; its MLP, tuning and
        search sections are not used.
    options : EnsembleOptions, optional
        The method's settings.
    """

    method = "ensemble"

    def __init__(self, problem, objective=None, config=None, *, options=None, **kwargs) -> None:
        self.options = options or EnsembleOptions()
        self.q = self.options.batch
        self.queries_per_iteration = self.q
        self.query_prefix = self.prefix_for(self.q)
        self._design_errors: dict[int, float] = {}  # out-of-bag error by design size
        super().__init__(problem, objective, config, **kwargs)
        if self.config.failure_policy == "penalty":
            raise ValueError("method 'ensemble' takes failure_policy classifier or exclude")

    @staticmethod
    def prefix_for(q: int) -> str:
        """Key prefix of the queries (a subclass running other proposals names its own)."""
        return ensemble_prefix(q)

    def iteration_of_key(self, key: str) -> int:
        return int(key[len(self.query_prefix) :]) // self.q

    # ------------------------------------------------------------------ initial design
    def design_capacity(self) -> int:
        if self.options.initial_rule == "fixed":
            return self.config.n_initial
        d = len(self.bounds)
        return max(self.config.n_initial, self.options.initial_max or 8 * (d + 1))

    def ask_initial(self) -> list:
        """The nominal and the first ``n_initial`` points, then the adaptive rule's chunks."""
        tasks = super().ask_initial()
        if tasks or self.options.initial_rule == "fixed":
            return tasks
        n = self.design_size()
        return [
            Task(key=initial_key(j), x=tuple(float(v) for v in self.design[j]))
            for j in range(self.config.n_initial, n)
            if initial_key(j) not in self._records
        ]

    def design_size(self) -> int:
        """Design points asked for so far: ``n_initial``, then the adaptive rule's chunks.

        A function of the told design points only (each chunk's decision fits the ensemble on
        the design below it with a seed of its own), so a resumed run grows the same design.
        """
        cfg, opts = self.config, self.options
        if opts.initial_rule == "fixed":
            return cfg.n_initial
        chunk = opts.initial_chunk or len(self.bounds) + 1
        n, sizes, errors = cfg.n_initial, [], []
        while True:
            if any(initial_key(j) not in self._records for j in range(n)):
                return n
            sizes.append(n)
            errors.append(self._design_error(n))
            e, prev = errors[-1], errors[-2] if len(errors) > 1 else math.inf
            fell = (
                not (math.isfinite(e) and math.isfinite(prev)) or e < (1 - opts.initial_tol) * prev
            )
            if n >= self._capacity or not fell:
                info = {"rule": "adaptive", "n_design": n, "sizes": sizes, "oob_error": errors}
                if self._get_meta("initial_design") != info:
                    self._put_meta("initial_design", info)
                return n
            n = min(n + chunk, self._capacity)

    def _design_error(self, n: int) -> float:
        """Out-of-bag error of the ensemble on the nominal and the first ``n`` design points."""
        cache = self._design_errors
        if n not in cache:
            keys = [NOMINAL, *(initial_key(j) for j in range(n))]
            ok = [self._records[k] for k in keys if k in self._records and self._records[k].ok]
            if len(ok) < 4:
                cache[n] = math.inf
            else:
                X = np.asarray([r.inputs for r in ok], dtype=float)
                Y = np.asarray([r.outputs for r in ok], dtype=float)
                seed = derive_seed(self.config.seed, -1, f"design/{n}")
                cache[n] = (
                    Ensemble(self.options.ensemble, self.bounds).fit(X, Y, seed).oob_error(X, Y)
                )
        return cache[n]

    def _extra_design_points(self) -> int:
        """Design points beyond ``n_initial`` (the adaptive rule's; those simulated use query
        budget, those the screen rejected do not)."""
        n = self.config.n_initial
        keys = (r.key for r in self._records.values() if r.source != SCREEN)
        return sum(j is not None and j >= n for j in map(initial_index, keys))

    def _batch_keys(self, b: int) -> list[str]:
        return [self.query_key(b * self.q + j) for j in range(self.q)]

    @property
    def iterations_done(self) -> int:
        """Iterations whose q queries have all been told (a partly told batch does not count)."""
        b = 0
        while all(k in self._records for k in self._batch_keys(b)):
            b += 1
        return b

    def method_info(self) -> dict[str, Any]:
        cfg = self.config
        settings = {"seed": cfg.seed, "failure_policy": cfg.failure_policy}
        settings["feasibility_weight"] = cfg.feasibility_weight
        return {"name": self.method, "settings": {**self.options.to_dict(), **settings}}

    # ------------------------------------------------------------------ decisions
    def _data(self, b: int) -> list:
        """Records the proposal of iteration ``b`` sees: initial data, iterations < b and the
        candidates of iteration ``b`` the screen rejected (:mod:`sbo.methods.screening`)."""
        return [
            r
            for r in self.records
            if is_initial_data(r.key)
            or r.iteration < b
            or (r.source == SCREEN and r.iteration == b)
        ]

    def trust_region_state(self, b: int) -> TrustRegionState:
        """The trust region before iteration ``b`` (replayed from the told losses)."""
        init = [self.loss(r) for r in self.records if is_initial_data(r.key)]
        told = range(min(b, self.iterations_done))  # (--async: the batches it sees)
        batches = [[self.loss(self._records[k]) for k in self._batch_keys(j)] for j in told]
        d, tr = len(self.bounds), self.options.trust_region
        return replay(tr, d, self.q, min(init, default=math.inf), batches)

    def stop_config(self):
        """The loop's configuration, its budget shortened by the adaptive design's extra points
        (they count against the query budget)."""
        cfg, extra = self.config, self._extra_design_points()
        if extra:
            left = max(cfg.max_iterations - math.ceil(extra / self.q), 0)
            cfg = dataclasses.replace(cfg, max_iterations=left)
        return cfg

    @property
    def supports_async(self) -> bool:  # one query per iteration: its own proposal
        return self.q == 1

    def lane_kwargs(self) -> dict[str, Any]:
        return {"options": self.options}

    def lane_meta_keys(self, i: int) -> list[str]:
        return [*super().lane_meta_keys(i), "initial_design"]

    def async_tasks(self, i: int) -> tuple[list, str | None]:
        X, stats = self.propose_batch(i)
        if X is None:
            return [], no_proposal_reason(stats)
        key = self.query_key(i)
        self._put_meta(f"proposal/{key}", stats[0])
        return [Task(key=key, x=tuple(float(v) for v in X[0]))], None

    def next_tasks(self) -> tuple[list, str | None]:
        b = self.iterations_done
        keys = self._batch_keys(b)
        if not any(k in self._records for k in keys):  # (a batch in flight is completed)
            best, targets = self.best_record(), self.objective.targets
            cfg = self.stop_config()
            reason = stop_before(b, cfg, best, targets, self._tolerances, self._best_loss)
            if reason is not None:
                return [], reason
        X, stats = self.propose_batch(b)
        if X is None:
            return [], no_proposal_reason(stats)
        width = self.bounds[:, 1] - self.bounds[:, 0]
        tasks = []
        for key, x, st in zip(keys, X, stats, strict=True):
            rec = self._records.get(key)
            if rec is None:
                self._put_meta(f"proposal/{key}", st)
                tasks.append(Task(key=key, x=tuple(float(v) for v in x)))
            elif not np.allclose(x, rec.inputs, rtol=1e-9, atol=1e-9 * width):
                raise RuntimeError(
                    f"stored {key} has other inputs than the ensemble proposes now: the store "
                    "was written with another seed or configuration"
                )
        return tasks, None

    def propose_batch(self, b: int) -> tuple[np.ndarray | None, list[dict[str, Any]]]:
        """The q inputs of iteration ``b`` (physical units, (q, d)) and one stats dict each."""
        t0 = time.perf_counter()
        opts, cfg = self.options, self.config
        data = self._data(b)
        ok = [r for r in data if r.ok]
        if len(ok) < 2:
            return None, {"error": "fewer than 2 successful evaluations to train on"}
        X = np.asarray([r.inputs for r in ok], dtype=float)
        Y = np.asarray([r.outputs for r in ok], dtype=float)
        ens = Ensemble(opts.ensemble, self.bounds).fit(X, Y, derive_seed(cfg.seed, b, "ensemble"))
        feas = feasibility_model(data, cfg, b)
        t_train = time.perf_counter() - t0
        lo_b, width = self.bounds[:, 0], self.bounds[:, 1] - self.bounds[:, 0]
        best = min(ok, key=self.loss)
        cons = loop_constraints(self)
        best_value = self.loss(best)
        if cons is not None:  # the centre and EI's incumbent by the constrained rank
            best = self.best_record() or best
            best_value = cons.value(self.objective, best.outputs, self.loss(best))
        center = (np.asarray(best.inputs) - lo_b) / width
        tr = self.trust_region_state(b)
        k = opts.global_every
        in_region = opts.trust_region.enabled and not (k and b % k == k - 1)
        lo, hi = region(center, tr.length, in_region)
        length = float(np.max(hi - lo))
        n_sobol = max(opts.starts - 1, 0)
        u0 = np.vstack([sobol(n_sobol, np.c_[lo, hi], derive_seed(cfg.seed, b, "starts")), center])
        gen = np.random.default_rng(derive_seed(cfg.seed, b, "thompson"))
        member = torch.from_numpy(gen.integers(opts.ensemble.members, size=len(u0)))
        acq = Acquisition(opts.acquisition, opts.kappa)
        lo_t, w_t = torch.from_numpy(lo_b), torch.from_numpy(width)

        def value(u: torch.Tensor, m: torch.Tensor = member) -> torch.Tensor:
            x = lo_t + u * w_t
            v = acq(member_losses(ens, self.objective, x, cons), best_value, m[: len(u)])
            if feas is not None:
                v = v + cfg.feasibility_weight * feas.penalty(x)
            return v

        with torch_threads(opts.ensemble.threads):
            u, vals = minimise(value, u0, lo, hi, opts.steps, opts.search_lr * length)
        evaluated = (np.asarray([r.inputs for r in data], dtype=float) - lo_b) / width
        groups = None
        if opts.acquisition == "thompson":  # slot j follows member perm[j]
            perm = gen.permutation(opts.ensemble.members)
            groups = [member.numpy() == perm[j % len(perm)] for j in range(self.q)]
        sep = opts.separation * length
        picked = select_batch(u, vals, self.q, evaluated, sep, groups)
        U = u[picked]
        if len(picked) < self.q:  # too few distinct minima: the region's Sobol points
            fill = sobol(64 * self.q, np.c_[lo, hi], derive_seed(cfg.seed, b, "fill"))
            with torch.no_grad(), torch_threads(opts.ensemble.threads):
                fvals = value(torch.from_numpy(fill), member[:0].new_zeros(len(fill))).numpy()
            more = select_batch(fill, fvals, self.q - len(picked), np.vstack([evaluated, U]), 0.0)
            U = np.vstack([U, fill[more]])
        Xq = np.clip(lo_b + U * width, self.bounds[:, 0], self.bounds[:, 1])
        stats = self._stats(ens, feas, Xq, tr, length, len(X), t_train, t0)
        if cons is not None:
            stats = [{**st, "constraint_mode": cons.mode} for st in stats]
        return Xq, stats

    def _stats(self, ens, feas, Xq, tr, length, n_train, t_train, t0) -> list[dict[str, Any]]:
        with torch.no_grad(), torch_threads(self.options.ensemble.threads):
            losses = member_losses(ens, self.objective, torch.from_numpy(Xq)).numpy()
        p_ok = feas.probability(Xq) if feas is not None else np.ones(len(Xq))
        total = time.perf_counter() - t0
        return [
            {
                "predicted_loss": float(losses[:, j].mean()),
                "predicted_spread": float(losses[:, j].std()),
                "p_ok": float(p_ok[j]),
                "tr_length": float(length),
                "tr": tr.to_dict(),
                "n_train": n_train,
                "train_s": t_train / self.q,
                "search_s": (total - t_train) / self.q,
            }
            for j in range(len(Xq))
        ]

    # ------------------------------------------------------------------ result
    def history(self) -> tuple[IterationStats, ...]:
        """One :class:`IterationStats` per told query (key order; iteration = query // q)."""
        init = [self.loss(r) for r in self.records if is_initial_data(r.key)]
        best, out = min(init, default=math.inf), []
        for rec in self.simulated():
            if is_initial_data(rec.key):
                continue
            best = min(best, self.loss(rec))
            st = self._get_meta(f"proposal/{rec.key}") or {}
            out.append(iteration_stats(rec, rec.iteration, self.loss(rec), best, st))
        return tuple(out)

    def result(self) -> Result:
        res = super().result()
        b = self.iterations_done
        queries = [r for r in self.simulated() if not is_initial_data(r.key)]
        extra = {
            "failure_handling": self.config.failure_policy,
            "initial_best_loss": res.extra.get("initial_best_loss"),
            "batch": self.q,
            "trust_region": self.trust_region_state(b).to_dict(),
            "feasible_share": sum(r.ok for r in queries) / len(queries) if queries else None,
            **({"constraints": res.extra["constraints"]} if "constraints" in res.extra else {}),
            "initial_design": self._get_meta("initial_design")
            or {"rule": self.options.initial_rule, "n_design": self.config.n_initial},
        }
        return dataclasses.replace(res, hyper={}, extra=extra)
