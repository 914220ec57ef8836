"""Regenerate docs/figures/twin_nominal.{png,csv,json}: the nominal i-loads flown by the twin.

Run: ``python scripts/twin_figures.py``. Flex and slosh on, still air (the defaults). Also
writes docs/figures/twin_cases.json, the table "Measured" of docs/twin.md: the nominal i-loads
in still air, without flex/slosh, with the paper's aero perturbation, heavy, in a headwind, in
a crosswind with turbulence and in severe turbulence (one flight each).
"""

from __future__ import annotations

import dataclasses
import json
from pathlib import Path

import alip
import twin
from twin.plot import plot_flight
from twin.version import source_state

OUT = Path(__file__).resolve().parent.parent / "docs" / "figures"


#: The cases of docs/twin.md's table: (label, vehicle, disturbances).
CASES = (
    ("twin, flex + slosh on (default)", twin.Vehicle(), twin.Disturbances()),
    ("twin, flex/slosh/wind off", twin.Vehicle(), twin.Disturbances(flex=False, slosh=False)),
    (
        "paper perturbation (drag +11 %, lift -1 %, Cm +13 %)",
        twin.Vehicle(drag=1.11, lift=0.99, pitch_moment=1.13),
        twin.Disturbances(),
    ),
    ("230 klb (ALIP planned for 215 klb)", twin.Vehicle(weight_lb=230_000.0), twin.Disturbances()),
    (
        "15 kt headwind at 20 ft, 1/7 power-law profile",
        twin.Vehicle(),
        twin.Disturbances(headwind_kt=15.0, wind_shear_exponent=1.0 / 7.0),
    ),
    (
        "10 kt crosswind + moderate turbulence (W20 30 kt, seed 3)",
        twin.Vehicle(),
        twin.Disturbances(crosswind_kt=10.0, turbulence="moderate", seed=3),
    ),
    (
        "severe turbulence (W20 45 kt, seed 2)",
        twin.Vehicle(),
        twin.Disturbances(turbulence="severe", seed=2),
    ),
)


def cases(ref) -> list[dict]:
    """One flight per :data:`CASES` entry: status, sink (ft/s), KEAS, ground speed (kt), x (ft)."""
    rows = []
    for label, vehicle, disturbances in CASES:
        td = twin.fly(ref, vehicle=vehicle, disturbances=disturbances)
        rows.append(
            {
                "case": label,
                "status": td.status,
                "sink_rate_fps": td.sink_rate_fps,
                "keas": td.keas,
                "horizontal_velocity_kt": td.horizontal_velocity_kt,
                "downrange_ft": td.downrange_ft,
            }
        )
    return rows


def main() -> None:
    source = source_state()  # commit, clean tree, simulation version: before writing figures
    OUT.mkdir(parents=True, exist_ok=True)
    ref = alip.solve(alip.ILoads.nominal())
    touchdown = twin.fly(ref, log=True)
    plot_flight(ref, touchdown, OUT / "twin_nominal.png")
    summary = {
        k: v
        for k, v in dataclasses.asdict(touchdown).items()
        if isinstance(v, (str, int, float, bool))
    }
    summary["alip_prediction"] = dataclasses.asdict(ref.touchdown)
    summary["source"] = source
    (OUT / "twin_nominal.json").write_text(json.dumps(summary, indent=2))
    print(json.dumps(summary, indent=2))
    table = {"cases": cases(ref), "source": source}
    (OUT / "twin_cases.json").write_text(json.dumps(table, indent=2))
    for row in table["cases"]:
        print(
            f"| {row['case']} | {row['status']} | {row['sink_rate_fps']:.2f} | {row['keas']:.1f} "
            f"| {row['horizontal_velocity_kt']:.1f} | {row['downrange_ft']:.0f} |"
        )


if __name__ == "__main__":
    main()
