"""Regenerate the paper's analyses on our twin: docs/figures/studies/* and docs/RESULTS.md.

Usage::

    python scripts/studies.py [--smoke] [--out DIR] [--only NAME,...] [--workers N] [--quiet]
                              [--store PATH] [--results PATH | --no-results] [--render-only]

Default (``make studies``): every analysis of :mod:`sbo.landing.studies` on the landing problem, outputs in
docs/figures/studies, simulations in runs/studies/store.sqlite (an interrupted run resumes from
it), and the studies section of docs/RESULTS.md rewritten. ``--smoke``: a budget of seconds, into
runs/studies-smoke (RESULTS.md untouched unless ``--results`` is given). ``--render-only``:
re-render the markdown and redraw the figures from the JSON files in ``--out``, computing
nothing.
Exit codes: 0 done, 2 bad flag.
"""

from __future__ import annotations

import argparse
import shlex
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from cli_common import OneLineParser, integer  # noqa: E402
from sbo.cli import EvaluatorOptions  # noqa: E402
from sbo.config import ConfigError  # noqa: E402
from sbo.landing.studies import (  # noqa: E402
    ANALYSES,
    StudyConfig,
    analytic_problems,
    landing_problems,
    render,
    run_studies,
)


def parse(argv: list[str] | None) -> argparse.Namespace:
    ap = OneLineParser(prog="studies.py", description=__doc__.splitlines()[0])
    ap.add_argument("--smoke", action="store_true", help="tiny budgets (seconds)")
    ap.add_argument("--out", type=Path, help="output directory of the JSON, CSV and PNG files")
    ap.add_argument("--only", default="", help=f"comma-separated analyses: {', '.join(ANALYSES)}")
    ap.add_argument("--workers", type=integer, default=2, help="parallel simulations (default 2)")
    ap.add_argument("--quiet", action="store_true", help="no progress bars")
    ap.add_argument("--store", type=Path, help="SQLite store of the simulations")
    ap.add_argument("--results", type=Path, help="markdown file whose studies section is replaced")
    ap.add_argument("--no-results", action="store_true", help="do not touch any RESULTS.md")
    ap.add_argument(
        "--render-only", action="store_true", help="only re-render markdown and figures"
    )
    ap.add_argument("--problem", choices=("landing", "landing-like"), default="landing")
    args = ap.parse_args(argv)
    try:
        EvaluatorOptions(args.workers)  # the one --workers rule of the engine's commands
    except ConfigError as exc:
        ap.error(str(exc))
    args.only = [s.strip() for s in args.only.split(",") if s.strip()]
    unknown = [s for s in args.only if s not in ANALYSES]
    if unknown:
        ap.error(f"--only: unknown analyses {', '.join(unknown)}; known: {', '.join(ANALYSES)}")
    tag = "studies-smoke" if args.smoke else "studies"
    if args.out is None:
        args.out = ROOT / "runs" / tag if args.smoke else ROOT / "docs" / "figures" / "studies"
    if args.store is None:
        args.store = ROOT / "runs" / tag / "store.sqlite"
    if args.results is None and not args.smoke and not args.no_results:
        args.results = ROOT / "docs" / "RESULTS.md"
    if args.no_results:
        args.results = None
    return args


def main(argv: list[str] | None = None) -> int:
    raw = sys.argv[1:] if argv is None else list(argv)
    args = parse(raw)
    if args.render_only:
        render(args.out, args.results, figures=True)
        print(f"studies: rendered {args.out / 'studies.md'}")
        return 0
    config = StudyConfig.smoke() if args.smoke else StudyConfig()
    problems = analytic_problems() if args.problem == "landing-like" else landing_problems()
    command = shlex.join(["python", "scripts/studies.py", *raw])
    info = run_studies(
        config,
        problems,
        args.out,
        args.store,
        only=args.only or None,
        workers=args.workers,
        progress=not args.quiet,
        command=command,
        results=args.results,
    )
    print(f"studies: {len(info['analyses'])} analyses in {info['wall_s']:.0f} s -> {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
