"""``python -m sbo.optimize``: run the surrogate-based optimisation and write its report.

Writes into ``--out``: ``store.sqlite`` (default store), ``results.json``, ``report.md`` and
``report.html`` (refreshed during the run, :mod:`sbo.report.live`), their figures (PNG + CSV:
``best_loss``, ``inputs``, ``accuracy``, and ``trajectories`` for the landing problem),
``history.csv``, ``evaluations.csv`` (and ``evaluations.parquet`` when pyarrow is installed).
With ``--schedule VARS`` (and ``--robust``) it designs a per-day i-load schedule instead: one robust
run per node under ``--out/node-<i>-<j>/``, then ``schedule.toml`` and its verification
(:mod:`sbo.landing.schedule_run`). Exit codes: 0 done, 2 bad flag/config/store, 1 store/disk failure mid-run (resumable),
130 interrupted (resume with ``--resume``).
"""

from __future__ import annotations

import dataclasses
import importlib.util
import sys
from collections.abc import Sequence
from typing import Any

from cli_common import error_line, fail
from sbo.config import ConfigError
from sbo.landing.optimize_cli import ObjectiveSettings, RunPlan, parse
from sbo.numerics import pin_kernels
from sbo.objective import Objective
from sbo.provenance import environment

__all__ = ["build_objective", "build_problem", "main", "run_plan"]


def build_problem(plan: RunPlan) -> Any:
    """The problem named by ``run.problem`` (landing, an analytic name, or module:function)."""
    from sbo.landing.standin import STANDINS, get_problem
    from sbo.problems.analytic import PROBLEMS

    analytic = sorted({**STANDINS, **PROBLEMS})

    name, aero = plan.run.problem, plan.run.aero
    if plan.robust is not None:
        if name != "landing":
            raise ConfigError(f"--robust / [robust] apply to --problem landing only, not {name!r}")
        from sbo.landing import build_robust_landing_problem

        return build_robust_landing_problem(aero, plan.robust)
    if name == "landing":
        from sbo.landing import build_landing_problem

        return build_landing_problem(aero)
    if aero:
        raise ConfigError(f"--aero applies to --problem landing only, not {name!r}")
    if name in analytic:
        return get_problem(name)
    if ":" in name:
        try:
            from sbo.problems import load_problem
        except ImportError as exc:
            raise ConfigError(f"user problems need sbo.problems: {exc}") from None
        try:
            return load_problem(name, **plan.problem_config)
        except Exception as exc:  # noqa: BLE001 - any failure to load is a config error
            raise ConfigError(f"cannot load problem {name!r}: {exc}") from None
    if plan.problem_config:
        raise ConfigError(
            f"[problem] settings apply to module:function / cmd: problems, not {name!r}"
        )
    raise ConfigError(
        f"unknown problem {name!r}; use landing, one of {analytic}, or module:function"
    )


def build_objective(problem: Any, settings: ObjectiveSettings) -> Objective:
    """Problem's default objective with the ``[objective]`` overrides applied."""
    names = tuple(problem.output_names)
    base = problem.default_objective() if hasattr(problem, "default_objective") else None
    targets = dict(zip(names, base.targets, strict=True)) if base else {}
    scales = dict(zip(names, base.scales, strict=True)) if base else {}
    weights = dict(zip(names, base.weights, strict=True)) if base else {}
    try:
        for label, over in (
            ("targets", settings.targets),
            ("scales", settings.scales),
            ("weights", settings.weights),
        ):
            unknown = sorted(set(over) - set(names))
            if unknown:
                raise ValueError(
                    f"objective.{label} names unknown outputs {unknown}; known: {names}"
                )
        targets.update(settings.targets)
        scales.update(settings.scales)
        weights.update(settings.weights)
        alpha = settings.alpha if settings.alpha is not None else (base.alpha if base else 1.0)
        return Objective.from_mapping(names, targets, scales, weights, alpha)
    except ValueError as exc:
        raise ConfigError(str(exc)) from None


def _fingerprint(problem: Any, objective: Objective, plan: RunPlan) -> dict:
    from sbo.config import to_dict
    from sbo.store.store import fingerprint_of

    decisions = to_dict(plan.loop)
    for volatile in ("max_iterations", "stop"):  # may change between resumes
        decisions.pop(volatile)
    extra = problem.fingerprint_extra() if hasattr(problem, "fingerprint_extra") else {}
    if plan.run.method != "surrogate":  # (the surrogate's stores keep their old fingerprint)
        extra["method"] = {"name": plan.run.method, "options": plan.method_options}
    if plan.run.lanes > 1:  # another information set per query: another run
        extra["lanes"] = plan.run.lanes
    return fingerprint_of(problem, objective=objective.to_dict(), loop=decisions, **extra)


def _check_method(plan: RunPlan, problem: Any, objective: Objective, config: Any) -> None:
    """Unknown ``--method`` or a bad ``[method]`` option: a :class:`ConfigError` before any run."""
    name = plan.run.method
    lanes = plan.run.lanes
    batch = plan.method_options.get("batch", 1)
    if lanes > 1 and (name not in ("surrogate", "ensemble") or batch != 1):
        raise ConfigError(
            f"--async {lanes} applies to --method surrogate or ensemble with batch 1, "
            f"not {name!r}" + (f" with batch {batch}" if name == "ensemble" else "")
        )
    if name == "surrogate":  # the default: no torch import before the store's disk checks
        if plan.method_options:
            raise ConfigError("[method] options apply to baseline methods, not 'surrogate'")
        return
    from sbo.methods import METHODS, make_baseline_for

    if name not in METHODS:
        raise ConfigError(f"unknown --method {name!r}; known: {', '.join(METHODS)}")
    try:
        make_baseline_for(name, len(problem.input_names), config, objective, plan.method_options)
    except ValueError as exc:
        raise ConfigError(str(exc)) from None


def _open_store(plan: RunPlan, fingerprint: dict) -> Any:
    """The run's store (:func:`sbo.cli.open_store`; ``--overwrite`` clears this run under the run
    lock, refused while another process runs it)."""
    from sbo.cli import open_store

    return open_store(
        plan.store_path,
        run_id=plan.run.run_id,
        fingerprint=fingerprint,
        resume=plan.resume,
        overwrite=plan.overwrite,
        holds=f"evaluations of run {plan.run.run_id!r}",
        instead="--overwrite to start over",
    )


def _expanding(plan: RunPlan, problem: Any, evaluator: Any, fingerprint: dict, store: Any) -> Any:
    """``evaluator`` wrapped to fly and store the N member flights of every robust query."""
    from sbo.evaluators.expansion import ExpandingEvaluator, open_member_store

    try:
        members = open_member_store(
            problem,
            plan.store_path,
            plan.run.run_id,
            fingerprint,
            resume=plan.resume,
            overwrite=plan.overwrite,
        )
    except BaseException:
        store.close()
        raise
    return ExpandingEvaluator(evaluator, members, plan.loop.seed)


def _live_report(plan: RunPlan, problem: Any, loop_cfg: Any) -> Any:
    """The report written during the run and at its end (:class:`sbo.report.live.LiveReport`)."""
    from sbo.report.live import LiveReport, trajectory_source
    from sbo.report.text import ReportContext

    method = "" if plan.run.method == "surrogate" else f" (method {plan.run.method})"
    note, flight_targets = "", {}
    if plan.robust is not None:
        from sbo.landing import LANDING_TARGETS

        note = (
            "The trajectories are still-air flights of the nominal and optimised i-loads; the "
            "robust objective's dispersed flights are in `flights.csv`."
        )
        flight_targets = LANDING_TARGETS
    context = ReportContext.of(problem, loop_cfg, note=note, flight_targets=flight_targets)
    title = f"SBO run: {plan.run.problem}{method}"
    fly = trajectory_source(problem)
    if fly is None:
        return LiveReport(plan.out_dir, title, context)
    from sbo.landing.report import trajectory_section

    section = trajectory_section
    if plan.robust is not None and plan.robust.chance:
        from sbo.landing.robust_verify import verification_lines

        def section(flights: Any, result: Any, *rest: Any) -> list[str]:
            return [*trajectory_section(flights, result, *rest), *verification_lines(result)]

    return LiveReport(plan.out_dir, title, context, fly, case_section=section)


def _verified(plan: RunPlan, problem: Any, loop: Any, result: Any, evaluator: Any) -> Any:
    """A chance-constrained run's result after its verification stage
    (:mod:`sbo.landing.robust_verify`): ``best`` is the chosen design, ``extra.verification``
    the verdicts. Unchanged for any other run or without a successful query."""
    if plan.robust is None or not plan.robust.chance:
        return result
    from sbo.landing.robust_verify import leading_candidates, monte_carlo_fly, verify

    cfg = plan.robust
    records = [r for r in loop.simulated()]
    cands = leading_candidates(
        records, loop.loss, problem.output_names, problem.constraint_outputs,
        cfg.verify_candidates,
    )  # fmt: skip
    if not cands:
        return result
    fly = monte_carlo_fly(
        problem, plan.store_path, plan.run.run_id, evaluator, plan.resume, plan.overwrite
    )
    mode = result.extra.get("constraints", {}).get("mode", "")
    v = verify(problem, cands, fly, len(evaluator.store), mode)
    chosen = next(r for r in records if r.key == v.design.candidate.key)
    best = loop._point(chosen)
    return dataclasses.replace(
        result, best=best, extra={**result.extra, "verification": v.to_dict()}
    )


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point; returns the exit code."""
    pin_kernels()  # before any torch computation: the same kernels on every machine
    try:
        plan = parse(argv)
    except (ConfigError, OSError) as exc:
        return fail("sbo.optimize", exc)
    if plan.schedule is not None:  # one robust run per node (sbo.landing.schedule_run)
        from sbo.landing.schedule_run import design_schedule

        return design_schedule(plan, run_plan)
    return run_plan(plan)


def run_plan(plan: RunPlan) -> int:
    """Run one parsed plan (a single run); returns the exit code."""
    prog = "sbo.optimize"
    try:
        problem = build_problem(plan)
        objective = build_objective(problem, plan.objective)
        loop_cfg = plan.loop
        if loop_cfg.stop.tolerances is None and getattr(problem, "default_tolerances", None):
            stop = dataclasses.replace(loop_cfg.stop, tolerances=dict(problem.default_tolerances))
            loop_cfg = loop_cfg.replace(stop=stop)
        unknown = sorted(set(loop_cfg.stop.tolerances or {}) - set(problem.output_names))
        if unknown:
            raise ConfigError(
                f"stop.tolerances name unknown outputs {unknown}; known: {problem.output_names}"
            )
        _check_method(plan, problem, objective, loop_cfg)
        evaluator = plan.run.evaluator_options().open()
        try:
            plan.out_dir.mkdir(parents=True, exist_ok=True)
            fingerprint = _fingerprint(problem, objective, plan)
            store = _open_store(plan, fingerprint)
            if plan.robust is not None:  # each query's N flights, stored as a second run
                evaluator = _expanding(plan, problem, evaluator, fingerprint, store)
        except BaseException:
            evaluator.close()
            raise
    except (ConfigError, OSError) as exc:
        return fail(prog, exc)

    from sbo.methods import make_method
    from sbo.report.live import RefreshingEvaluator
    from sbo.store import export
    from sbo.store.store import StoreError

    live = _live_report(plan, problem, loop_cfg)
    refreshing = RefreshingEvaluator(evaluator)
    try:
        with store:
            loop = make_method(
                plan.run.method,
                problem,
                objective,
                loop_cfg,
                options=plan.method_options,
                store=store,
                evaluator=refreshing,
                progress=not plan.run.quiet,
                lanes=plan.run.lanes,
            )
            refreshing.callback = lambda: live.maybe_refresh(loop.result)
            try:
                live.maybe_refresh(loop.result)  # the page exists from the start
                result = _verified(plan, problem, loop, loop.run(), evaluator)
            except KeyboardInterrupt:
                _final_page(live, loop)
                print(
                    f"\n{prog}: interrupted; {len(store)} evaluations are in {plan.store_path}; "
                    "continue with --resume",
                    file=sys.stderr,
                )
                return 130
            out = plan.out_dir
            from twin.version import source_state

            result.save_json(out / "results.json", {**source_state(), **environment()})
            export.export_csv(store, out / "evaluations.csv")
            if plan.robust is not None:
                export.export_csv(evaluator.store, out / "flights.csv")
            if importlib.util.find_spec("pyarrow") is not None:  # optional extra
                export.export_parquet(store, out / "evaluations.parquet")
            report = live.refresh(result, running=False)
    except (StoreError, OSError) as exc:  # e.g. disk full mid-run: what is stored is kept
        first = error_line(exc)
        return fail(
            prog, f"{first}; the store keeps every finished evaluation, continue with --resume", 1
        )
    finally:
        live.close()
        evaluator.close()
    red = result.reduction
    red_s = f", {100 * red:.1f} % below nominal" if red is not None else ""
    nominal = f"{result.nominal.loss:.4g}" if result.nominal else "n/a"
    best = f"{result.best.loss:.4g}" if result.best else "n/a"
    screened = result.n_screened
    screened_s = f" (+{screened} screened out, not flown)" if screened else ""
    print(
        f"{prog}: {result.stop_reason} after {result.iterations} iterations, "
        f"{result.n_evaluations} evaluations{screened_s}; loss nominal {nominal} -> best "
        f"{best}{red_s}{_verdict_note(result)}"
    )
    print(f"{prog}: report: {report}")
    return 0


def _verdict_note(result: Any) -> str:
    """The closing line's verdict of a chance-constrained run (empty for any other)."""
    v = result.extra.get("verification")
    if not v:
        return ""
    return (
        f"; verified design {v['chosen_key']}: {v['status']} ({v['rule']}; search mode "
        f"{v['mode']}; {v['n_design_flights']} design + {v['n_verification_flights']} "
        "verification flights)"
    )


def _final_page(live: Any, loop: Any) -> None:
    """After an interrupt: the report once more, marked interrupted and without reloading."""
    try:
        result = dataclasses.replace(loop.result(), stop_reason="interrupted")
        live.refresh(result, running=False, fly_new=False)
    except BaseException:  # noqa: BLE001 - best effort (also a second Ctrl-C): the store has it
        pass


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
