"""Drive a :class:`~sbo.methods.loop.MethodLoop` to its end: :func:`drive`.

Ask, evaluate and tell until a stopping criterion holds, with tqdm progress bars (the design's,
then the queries'). Ask/tell (a batch depends on the records told before it): only a batch's
evaluate-and-store step is :func:`sbo.evaluators.tasks.run_missing` (tell's records, then told).
With ``loop.lanes > 1`` the lanes start with the run and propose the queries after the design
(:mod:`sbo.methods.asynchronous`).
"""

from __future__ import annotations

from typing import Any

from sbo.result import Result
from sbo.store.keys import is_initial_data

__all__ = ["drive"]


def drive(loop: Any) -> Result:
    """Run ``loop`` (its evaluator, or a serial one made and closed here); its :class:`Result`."""
    from tqdm.auto import tqdm

    from sbo.evaluators import make_evaluator
    from sbo.evaluators.tasks import run_missing

    own = loop.evaluator is None
    if own:
        loop.evaluator = make_evaluator()
    n0, done0 = loop.config.n_initial + 1, sum(1 for k in loop._records if is_initial_data(k))
    quiet = not loop.progress
    bar_init = tqdm(total=n0, initial=done0, desc="initial design", disable=quiet)
    bar_iter = lanes = None
    try:
        if loop.lanes > 1 and loop._stop_reason is None:
            from sbo.methods.asynchronous import run_lanes, start_lanes, stop_lanes

            lanes = start_lanes(loop)  # they start while the design flies
        while True:
            if bar_iter is None and len(loop.ask_initial()) == 0:
                bar_init.close()
                n_q = loop.config.max_iterations * loop.queries_per_iteration
                done = sum(not is_initial_data(r.key) for r in loop.simulated())
                bar_iter = tqdm(total=n_q, initial=done, desc="queries", disable=quiet)
                bar_iter.set_postfix_str(f"best={loop._best_loss():.4g} (training)")
            if bar_iter is not None and lanes is not None:
                run_lanes(loop, bar_iter, lanes)  # the queries, ``lanes`` proposals at a time
                break
            tasks = loop.ask()
            if not tasks:
                break
            bar = bar_init if bar_iter is None else bar_iter
            stored = run_missing(
                loop.evaluator, loop.problem, tasks, loop._record_of, store=loop.store
            )
            for task, rec in stored:
                loop._told(task, rec)
                bar.set_postfix(best=f"{loop._best_loss():.4g}", refresh=False)
                bar.update(1)
    finally:
        if lanes is not None:
            stop_lanes(lanes)
        bar_init.close()
        if bar_iter is not None:
            bar_iter.close()
        if own:
            loop.evaluator.close()
            loop.evaluator = None
    return loop.result()
