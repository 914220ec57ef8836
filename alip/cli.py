"""``python -m alip``: solve a reference trajectory and print (or plot) it.

Exit codes: 0 solved; 1 infeasible i-loads (the condition is printed); 2 bad input (one line,
names the field and the allowed range).
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

from alip.errors import ILoadsError, InfeasibleILoads
from alip.iloads import ILoads
from cli_common import OneLineParser, fail

__all__ = ["main", "load_iloads_arg"]

PROG = "python -m alip"


def load_iloads_arg(value: str) -> ILoads:
    """``nominal`` or a JSON/TOML file path -> ILoads (raises ILoadsError)."""
    if value == "nominal":
        return ILoads.nominal()
    path = Path(value)
    if not path.is_file():
        raise ILoadsError(
            f"--iloads: no such file {value!r} (give 'nominal' or a .json/.toml file)"
        )
    return ILoads.from_file(path)


def _writable_target(path: str, flag: str) -> Path:
    target = Path(path)
    parent = target.parent if str(target.parent) else Path(".")
    if not parent.is_dir():
        raise ILoadsError(f"{flag}: directory {str(parent)!r} does not exist")
    return target


def _table(ref) -> str:
    s = ref.summary()
    lines = ["i-loads"]
    for spec in ILoads.specs():
        lines.append(
            f"  {spec.name:<20} {s['iloads'][spec.name]:>12.2f}  {spec.unit:<5} {spec.meaning}"
        )
    g = s["geometry"]
    lines.append("derived geometry")
    for key in (
        "x_start_ft",
        "x_flare_ft",
        "x_tangent_ft",
        "x_center_ft",
        "h_center_ft",
        "x_exp_ft",
        "h_exp_ft",
        "h_decay_ft",
        "junction_slope_deg",
        "x_gear_ft",
        "x_final_flare_ft",
    ):
        lines.append(f"  {key:<20} {g[key]:>12.2f}")
    lines.append(f"  {'tau_final_flare_s':<20} {s['tau_final_flare_s']:>12.2f}")
    lines.append(f"  {'nz_pullup_g':<20} {s['nz_pullup_g']:>12.3f}")
    sb = s["speedbrake"]
    lines.append("speedbrake")
    lines.append(f"  {'steep_deg':<20} {sb['steep_deg']:>12.2f}  (holds qbar_ref at h_flare)")
    lines.append(
        f"  {'final_deg':<20} {sb['final_deg']:>12.2f}  (from h_flare, ramp {sb['rate_dps']:g} deg/s)"
    )
    lines.append("predicted touchdown")
    for key, value in s["touchdown"].items():
        lines.append(f"  {key:<20} {value:>12.2f}")
    st = s["stats"]
    lines.append(
        f"solve: {st['wall_s'] * 1e3:.1f} ms, {st['newton_iterations']} Newton iterations, residual {st['residual_kt']:.1e} kt"
    )
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    parser = OneLineParser(
        prog=PROG, description="Solve an approach-and-landing reference trajectory."
    )
    parser.add_argument(
        "--iloads", default="nominal", help="'nominal' or a JSON/TOML file (partial files allowed)"
    )
    parser.add_argument("--json", action="store_true", help="print one JSON object")
    parser.add_argument("--plot", metavar="PNG", help="draw altitude/speed/speedbrake vs downrange")
    args = parser.parse_args(argv)
    try:
        iloads = load_iloads_arg(args.iloads)
        plot_path = _writable_target(args.plot, "--plot") if args.plot else None
    except ILoadsError as exc:
        return fail(PROG, exc)
    from alip.solve import solve  # heavy imports only after the input is known good

    try:
        ref = solve(iloads)
    except InfeasibleILoads as exc:
        if args.json:
            print(
                json.dumps(
                    {
                        "status": "infeasible",
                        "condition": exc.condition,
                        "reason": str(exc),
                        "iloads": iloads.to_dict(),
                    }
                )
            )
        else:
            print(f"infeasible i-loads: {exc}", file=sys.stderr)
        return 1
    if plot_path is not None:
        from alip.plot import plot_reference

        plot_reference(ref, plot_path)
    if args.json:
        print(json.dumps({"status": "ok", **ref.summary()}))
    else:
        print(_table(ref))
        if plot_path is not None:
            print(f"plot: {plot_path} (numbers: {plot_path.with_suffix('.csv')})")
    return 0
