"""``python -m sbo.montecarlo``: fly an i-load set through Monte Carlo dispersions.

Writes into ``--out``: ``store.sqlite`` (every flight, as it finishes), ``summary.json``,
``report.md`` and ``report.html`` with PNG figures and a CSV of each figure's numbers, all with
the requirements verdict, overall and per day class (``--requirements``; ``--until-decided``
flies in looks until it is decided, the first at ``--min-flights``:
:mod:`sbo.landing.montecarlo.decide`, :mod:`sbo.landing.montecarlo.by_class`,
docs/requirements.md). ``python -m twin.montecarlo`` is an alias (:mod:`twin.montecarlo`).
Exit codes: 0 done, 2 bad input (one line naming the field), 1 store or disk failure mid-run
(resumable), 130 interrupted (continue with ``--resume``).
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path
from typing import Any

from cli_common import OneLineParser, error_line, fail, positive_int
from sbo.cli import add_evaluator_options, add_seed_option
from twin.disturbances import TURBULENCE_LEVELS

__all__ = ["main"]

PROG = "python -m sbo.montecarlo"


def build_parser() -> argparse.ArgumentParser:
    p = OneLineParser(prog=PROG, description=__doc__.split("\n\n")[0])
    p.add_argument("--iloads", default="nominal", help="'nominal' or a JSON/TOML i-load file")
    p.add_argument(
        "--schedule",
        default=None,
        metavar="TOML",
        help="fly an i-load schedule ([schedule] table) instead of --iloads: each day the "
        "i-loads for its weight and forecast headwind",
    )
    p.add_argument("--aero", default="", help="aero scales, e.g. drag=1.11,lift=0.99")
    p.add_argument("--n", type=positive_int, default=1000, help="flights (default 1000)")
    p.add_argument("--dispersions", default=None, metavar="TOML", help="dispersion file")
    p.add_argument(
        "--turbulence",
        default=None,
        choices=tuple(TURBULENCE_LEVELS),
        help="turbulence level at full MIL-spec intensity (default: the file's, else moderate)",
    )
    add_seed_option(p, default=0, help="seed of the draws, 0 .. 2**31 - 1 (default 0)")
    add_evaluator_options(p, workers=1)
    p.add_argument("--timeout", type=float, default=None, metavar="S", help="per-flight timeout")
    p.add_argument("--out", default="runs/montecarlo", help="output directory")
    p.add_argument("--resume", action="store_true", help="continue the run in --out")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.add_argument(
        "--requirements",
        default="default",
        metavar="FILE|default",
        help="requirements judged: 'default' or a TOML [requirements] table over the defaults",
    )
    p.add_argument(
        "--confidence",
        type=float,
        default=0.95,
        help="one-sided confidence of the verdict, in (0, 1) (default 0.95)",
    )
    p.add_argument(
        "--until-decided",
        action="store_true",
        help="fly in batches until every evaluated requirement is decided, --n at most",
    )
    p.add_argument(
        "--batch-flights",
        type=positive_int,
        default=500,
        metavar="N",
        help="flights per look of --until-decided (default 500)",
    )
    p.add_argument(
        "--min-flights",
        type=positive_int,
        default=None,
        metavar="N",
        help="flights of the first look of --until-decided, <= --n (default --batch-flights)",
    )
    return p


def _check_looks(args: argparse.Namespace) -> None:
    """``--min-flights`` applies to ``--until-decided`` and is at most ``--n``."""
    if args.min_flights is None:
        return
    if not args.until_decided:
        raise ValueError("--min-flights: applies only with --until-decided")
    if args.min_flights > args.n:
        raise ValueError(f"--min-flights: must be in 1 .. --n ({args.n}), got {args.min_flights}")


def _config(args: argparse.Namespace) -> Any:
    from alip.cli import load_iloads_arg
    from sbo.config import check_seed
    from sbo.landing.montecarlo.run import MonteCarloConfig
    from twin.dispersions import Dispersions
    from twin.vehicle import Vehicle, parse_aero

    seed = check_seed(args.seed, "--seed")
    iloads = load_iloads_arg(args.iloads)
    schedule = None
    if args.schedule is not None:
        from sbo.landing.schedule import ILoadSchedule

        if args.iloads != "nominal":
            raise ValueError("--schedule: fly a schedule or --iloads, not both")
        schedule = ILoadSchedule.from_file(args.schedule)
    try:
        vehicle = Vehicle(**(parse_aero(args.aero) if args.aero else {}))
    except ValueError as exc:  # name the flag: a scale outside the twin's range
        msg = str(exc)
        raise ValueError(msg if msg.startswith("--aero") else f"--aero: {msg}") from None
    dispersions = (
        Dispersions.from_file(args.dispersions) if args.dispersions else Dispersions.default()
    )
    if args.turbulence is not None:
        dispersions = Dispersions(sources=dispersions.sources, turbulence=args.turbulence)
    return MonteCarloConfig(
        iloads=iloads,
        vehicle=vehicle,
        dispersions=dispersions,
        n=args.n,
        seed=seed,
        schedule=schedule,
    )


def _open_store(config: Any, problem: Any, out: Path, resume: bool) -> Any:
    from sbo.cli import open_store
    from sbo.landing.montecarlo.run import RUN_ID

    return open_store(
        out / "store.sqlite",
        run_id=RUN_ID,
        fingerprint=config.fingerprint(problem),
        resume=resume,
        holds="flights",
        instead="use another --out",
    )


def main(argv: list[str] | None = None) -> int:
    """Entry point; returns the exit code."""
    args = build_parser().parse_args(argv)
    from alip import InfeasibleILoads, solve
    from alip.errors import ILoadsError
    from sbo.cli import EvaluatorOptions
    from sbo.evaluators import EvaluatorError
    from sbo.landing.day_classes import day_classes
    from sbo.landing.montecarlo.run import flight_problem
    from sbo.store.errors import StoreError
    from twin.dispersions import DispersionsError

    out = Path(args.out)
    try:
        _check_looks(args)
        options = EvaluatorOptions(args.workers, args.dask, args.timeout)
        config = _config(args)
        requirements = _requirements(args, config)
        day_classes()  # the per-class bands are read before flying, so a bad table fails first
        reference = None
        if config.schedule is None:
            try:
                reference = solve(config.iloads)
            except InfeasibleILoads as exc:
                raise ValueError(f"--iloads: ALIP cannot plan these i-loads: {exc}") from None
        else:
            _check_schedule_nodes(config.schedule)
        problem = flight_problem(config, reference)
        out.mkdir(parents=True, exist_ok=True)
        evaluator = options.open()
        try:
            store = _open_store(config, problem, out, args.resume)
        except BaseException:
            evaluator.close()
            raise
    except (ValueError, ILoadsError, DispersionsError, EvaluatorError, StoreError, OSError) as exc:
        return fail(PROG, exc)
    return _fly(args, config, reference, store, evaluator, out, requirements)


def _check_schedule_nodes(schedule: Any) -> None:
    """Every node's i-load set is one ALIP can plan (a day between nodes may still fail)."""
    import itertools

    from alip import ILoads, InfeasibleILoads, solve

    for i, (point, vec) in enumerate(
        zip(itertools.product(*schedule.nodes), schedule.iloads, strict=True)
    ):
        try:
            solve(ILoads.from_vector(vec))
        except InfeasibleILoads as exc:
            where = ", ".join(f"{v}={x:g}" for v, x in zip(schedule.variables, point, strict=True))
            raise ValueError(
                f"--schedule: node[{i}] ({where}): ALIP cannot plan its i-loads: {exc}"
            ) from None


def _requirements(args: argparse.Namespace, config: Any) -> Any:
    from sbo.landing.montecarlo.decide import load_requirements

    if not 0.0 < args.confidence < 1.0:
        raise ValueError(f"--confidence: must be in (0, 1), got {args.confidence!r}")
    return load_requirements(args.requirements, config.runway)


def _fly(
    args: Any,
    config: Any,
    reference: Any,
    store: Any,
    evaluator: Any,
    out: Path,
    requirements: Any,
) -> int:
    from sbo.landing.montecarlo import decide
    from sbo.landing.montecarlo.run import run_montecarlo
    from sbo.store.errors import StoreError

    t0 = time.perf_counter()
    already = len(store)
    try:
        with store:
            from tqdm.auto import tqdm

            bar = tqdm(
                total=config.n,
                initial=min(already, config.n),
                disable=args.quiet,
                desc="flights",
                unit="flight",
            )

            def fly(c: Any) -> list:
                return run_montecarlo(c, reference, store, evaluator, lambda _f: bar.update(1))

            try:
                if args.until_decided:
                    flights, looks = decide.fly_until_decided(
                        config,
                        fly,
                        requirements,
                        args.batch_flights,
                        args.confidence,
                        args.min_flights,
                    )
                else:
                    flights, looks = fly(config), None
            except KeyboardInterrupt:
                print(
                    f"\n{PROG}: interrupted; {len(store)} flights are in {out / 'store.sqlite'}; "
                    "continue with --resume",
                    file=sys.stderr,
                )
                return 130
            finally:
                bar.close()
    except (StoreError, OSError) as exc:
        first = error_line(exc)
        return fail(PROG, f"{first}; finished flights are stored, continue with --resume", 1)
    finally:
        evaluator.close()
    return _publish(args, config, requirements, flights, looks, out, t0)


def _publish(
    args: Any, config: Any, requirements: Any, flights: list, looks: Any, out: Path, t0: float
) -> int:
    """Judge the flights (overall and per day class), write summary.json, report.md,
    report.html and the figures, and print the verdict; returns 0."""
    from sbo.landing.montecarlo import decide
    from sbo.landing.montecarlo.by_class import class_lines, class_matrix_markdown, verdict_by_class
    from sbo.landing.montecarlo.report import write_report
    from sbo.landing.montecarlo.run import write_summary
    from twin.version import source_state

    confidence = looks.per_look if looks else args.confidence
    verdict = decide.judge(requirements, flights, confidence, config.seed)
    looks = looks or decide.one_look(config, verdict, args.confidence)
    by_class = verdict_by_class(requirements, flights, confidence, config.seed)
    scheduled = {}
    if config.schedule is not None:
        from sbo.landing.montecarlo.by_cell import verdict_by_cell

        scheduled = {
            "schedule": config.schedule.to_dict(),
            "verdict_by_cell": verdict_by_cell(
                config.schedule, requirements, flights, confidence, config.seed
            ),
        }
    summary = write_summary(
        flights,
        config,
        out / "summary.json",
        extra={
            **scheduled,
            "iloads": None if config.schedule is not None else config.iloads.to_dict(),
            "vehicle": repr(config.vehicle),
            "seed": config.seed,
            "source": source_state(),
            "wall_s": time.perf_counter() - t0,
            "verdict": decide.verdict_summary(requirements, verdict, looks),
            "verdict_by_class": by_class,
        },
    )
    flown = f"schedule {args.schedule}" if config.schedule is not None else f"{args.iloads} i-loads"
    title = f"Monte Carlo: {flown}, {config.dispersions.turbulence} turbulence"
    section = decide.verdict_markdown(verdict, looks)
    if config.schedule is not None:
        from sbo.landing.montecarlo.by_cell import cell_table_markdown

        section += "\n## Requirements verdict by schedule cell\n\n" + _CELL_NOTE + "\n\n"
        section += cell_table_markdown(summary["verdict_by_cell"])
    section += "\n## Requirements verdict by day class\n\n" + _CLASS_NOTE + "\n\n"
    section += class_matrix_markdown(by_class)
    report = write_report(flights, summary, out, config.runway, config.limits, title, section)
    html = _write_html(args, config, requirements, verdict, flights, summary, looks, out, title)
    ok = summary["statuses"].get("ok", 0)
    sink = summary["outputs"]["sink_rate_fps"]["p99"]
    sink_s = f", sink p99 {sink:.2f} ft/s" if sink is not None else ""
    print(f"{PROG}: {summary['n']} flights, {ok} ok ({100 * ok / summary['n']:.1f} %){sink_s}")
    print(f"{PROG}: report: {report} and {html.name}")
    print(f"\n{looks.line()}\n{verdict.to_markdown()}", end="")
    print("\n" + "\n".join(class_lines(by_class)))
    if config.schedule is not None:
        from sbo.landing.montecarlo.by_cell import cell_lines

        print("\n".join(cell_lines(summary["verdict_by_cell"])))
    return 0


#: What the per-class tables are (report.md, docs/requirements.md).
_CLASS_NOTE = (
    "The same verdict over the flights of each day-class band, at the same confidence as the "
    "table above: a diagnostic of where the design fails, not corrected for the number of "
    "bands, and not used to stop the looks. A band with few flights is mostly undecided."
)


#: What the per-cell tables of a scheduled run are (report.md, docs/robust.md).
_CELL_NOTE = (
    "The verdict over the days whose known quantities (weight, forecast headwind) fall in each "
    "cell of the schedule, at the same confidence as the table above. Each cell is a band the "
    "schedule is designed for and verified on; a cell's demonstrated holds for that cell alone."
)


def _write_html(
    args: Any,
    config: Any,
    requirements: Any,
    verdict: Any,
    flights: list,
    summary: dict,
    looks: Any,
    out: Path,
    title: str,
) -> Path:
    """The verdict figures and ``report.html``."""
    from sbo.landing.montecarlo.report import report_markdown
    from sbo.landing.montecarlo.verdict_figures import write_verdict_figures
    from sbo.landing.montecarlo.verdict_html import write_verdict_html

    figures = write_verdict_figures(requirements, verdict, flights, out)
    source = summary["source"]
    run = {
        "i-loads": args.schedule if config.schedule is not None else args.iloads,
        "i-load values": summary["iloads"] if summary["iloads"] else summary.get("schedule"),
        "aero": args.aero or "nominal",
        "turbulence": config.dispersions.turbulence,
        "dispersions": args.dispersions or "default",
        "dispersion set": summary["dispersions"],
        "seed": config.seed,
        "flights": summary["n"],
        "commit": source["commit"] + ("" if source["clean"] in (True, None) else " (dirty)"),
        "simulation version": source["simulation_version"],
        "vehicle": summary["vehicle"],
        "requirements": args.requirements,
        "requirement set": summary["verdict"]["requirements"],
        "wall time, s": f"{summary['wall_s']:.1f}",
    }
    return write_verdict_html(
        out, title, summary["verdict"], summary["verdict_by_class"], looks.line(), figures,
        report_markdown(summary), run,
    )  # fmt: skip
