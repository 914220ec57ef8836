"""What each guidance change bought: the day classes flown with the nominal i-loads, per variant.

Each *part* is one guidance variant (:data:`VARIANTS`: module globals of ``twin.guidance`` set
before the flights; ``baseline`` is the guidance before the changes). A part flies the same days
for every variant: draws ``0 .. n-1`` of seed ``--seed`` of each day class (:data:`CLASSES`, a
``[dispersions]`` table over the defaults, moderate turbulence), with the nominal i-loads and the
default runway, and the still-air nominal flight. It writes ``docs/results/guidance/<part>.json``
(provenance, per-class figures) after every class, so a killed study resumes at the class it was
flying; a part whose file holds every class at the same ``--n`` and ``--seed`` is not flown again
(``--force`` re-flies it). Then the table between the markers of docs/twin.md is rendered from
every part's file. One command re-runs it all::

    .venv/bin/python scripts/guidance_study.py --workers 2            # every part, n = 200
    .venv/bin/python scripts/guidance_study.py --parts baseline --force
    .venv/bin/python scripts/guidance_study.py --render-only
"""

from __future__ import annotations

import argparse
import importlib
import json
import math
import os
import sys
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path
from typing import Any

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
os.environ.setdefault("OMP_NUM_THREADS", "1")

sys.path.insert(0, str(ROOT / "scripts"))
from docblocks import markers, replace_block, stale_note  # noqa: E402

from twin.version import simulation_version, source_state  # noqa: E402

OUT_DIR = ROOT / "docs" / "results" / "guidance"
DOC = ROOT / "docs" / "twin.md"
BLOCK = "guidance-study"
BEGIN, END = markers(BLOCK)

#: Day classes: a ``[dispersions]`` table each, over the default set (moderate turbulence).
CLASSES: dict[str, dict[str, Any]] = {
    "headwind 15-25 kt, shear 0.1-0.4": {
        "headwind_kt": {"distribution": "uniform", "lo": 15.0, "hi": 25.0},
        "wind_shear_exponent": {"distribution": "uniform", "lo": 0.1, "hi": 0.4},
    },
    "tailwind 0-10 kt": {"headwind_kt": {"distribution": "uniform", "lo": -10.0, "hi": 0.0}},
    "heavy 220-230 klb": {"weight_lb": {"distribution": "uniform", "lo": 220e3, "hi": 230e3}},
    "crosswind 10-15 kt": {"crosswind_kt": {"distribution": "uniform", "lo": 10.0, "hi": 15.0}},
    "default set": {},
}

#: Guidance variants: ``{part: {"module.GLOBAL": value}}``, every flag of the changes set
#: explicitly (a part is the guidance with the changes up to its own).
_SB = "twin.guidance.speedbrake."
_GEAR = "twin.guidance.gear."
VARIANTS: dict[str, dict[str, Any]] = {
    "baseline": {_SB + "WIND_AWARE": False, _GEAR + "LOW_ENERGY_GEAR": False},
    "wind-target-half": {
        _SB + "WIND_AWARE": True,
        _SB + "K_WIND": 0.5,
        _SB + "WIND_DEADBAND_KT": 0.0,
        _GEAR + "LOW_ENERGY_GEAR": False,
    },
    "wind-aware-speedbrake": {
        _SB + "WIND_AWARE": True,
        _SB + "K_WIND": 1.0,
        _SB + "WIND_DEADBAND_KT": 10.0,
        _GEAR + "LOW_ENERGY_GEAR": False,
    },
    "energy-aware-gear": {
        _SB + "WIND_AWARE": True,
        _SB + "K_WIND": 1.0,
        _SB + "WIND_DEADBAND_KT": 10.0,
        _GEAR + "LOW_ENERGY_GEAR": True,
        _GEAR + "LOW_ENERGY_KT": 5.0,
        _GEAR + "H_GEAR_LOW_ENERGY_FT": 150.0,
    },
}

#: What each part changes, for the table.
CHANGES = {
    "baseline": "the guidance before the changes: speed target ALIP's KEAS, gear at h_gear",
    "wind-target-half": "speed target + 0.5 x estimated headwind (first try, no deadband)",
    "wind-aware-speedbrake": "speed target + 1.0 x (estimated headwind - 10 kt), "
    "fading out 500 -> 100 ft (the shipped law)",
    "energy-aware-gear": "and the gear waits to 150 ft when > 5 kt slow at h_gear "
    "(the shipped guidance)",
}


def _apply(settings: dict[str, Any]) -> None:
    for dotted, value in settings.items():
        module, name = dotted.rsplit(".", 1)
        mod = importlib.import_module(module)
        if not hasattr(mod, name):
            raise AttributeError(f"{module} has no {name}")
        setattr(mod, name, value)


_STATE: dict[str, Any] = {}


def _init(part: str) -> None:
    """Worker initialiser: the variant's globals, the nominal reference planned once."""
    import alip

    _apply(VARIANTS[part])
    _STATE["ref"] = alip.solve(alip.ILoads.nominal())


def _fly(job: tuple[str, int, int]) -> dict[str, Any]:
    """One flight: (class, seed, index) -> its touchdown fields."""
    import twin
    from twin.dispersions import Dispersions, flight_inputs
    from twin.runway import Runway

    cls, seed, index = job
    ref = _STATE["ref"]
    if cls == "still air":
        td = twin.fly(ref)
    else:
        draw = Dispersions.from_mapping(CLASSES[cls]).draw(seed, index)
        vehicle, dist = flight_inputs(draw, twin.Vehicle(), float(ref.touchdown.time_s))
        td = twin.fly(ref, vehicle=vehicle, disturbances=dist, runway=Runway())
    keys = ("status", "sink_rate_fps", "keas", "downrange_ft", "pitch_deg", "nz_max_g")
    return {k: getattr(td, k) for k in keys}


def _q(a: np.ndarray, p: float) -> float | None:
    a = a[np.isfinite(a)]
    return round(float(np.percentile(a, p)), 2) if a.size else None


def figures(rows: list[dict[str, Any]]) -> dict[str, Any]:
    """Per-class figures of the flights ``rows`` (fields of :func:`_fly`)."""
    n = len(rows)
    statuses: dict[str, int] = {}
    for r in rows:
        statuses[r["status"]] = statuses.get(r["status"], 0) + 1
    sink = np.array([r["sink_rate_fps"] for r in rows], dtype=float)
    keas = np.array([r["keas"] for r in rows], dtype=float)
    x = np.array([r["downrange_ft"] for r in rows], dtype=float)
    nz = np.array([r.get("nz_max_g", math.nan) for r in rows], dtype=float)
    fin = keas[np.isfinite(keas)]
    return {
        "n": n,
        "statuses": dict(sorted(statuses.items())),
        "crash_rate": statuses.get("crashed", 0) / n,
        "non_ok_rate": 1.0 - statuses.get("ok", 0) / n,
        "sink_p99_fps": _q(sink, 99),
        "keas_mean": round(float(fin.mean()), 2) if fin.size else None,
        "keas_p99": _q(keas, 99),
        "downrange_p01_ft": _q(x, 1),
        "downrange_p99_ft": _q(x, 99),
        "nz_max_p99_g": _q(nz, 99),
        "failed_draws": [i for i, r in enumerate(rows) if r["status"] != "ok"],
    }


def _provenance() -> dict[str, Any]:
    from sbo.provenance import package_versions

    versions = {"python": sys.version.split()[0]}
    versions.update(package_versions(("jsbsim", "numpy", "casadi", "scipy")))
    return {**source_state(), "packages": versions}


def run_part(
    part: str, n: int, seed: int, workers: int, force: bool, provenance: dict[str, Any]
) -> dict[str, Any]:
    """Fly (or resume) one part; returns its JSON record (written after every class).

    ``provenance`` is taken once, before the first part writes its file (the files are tracked,
    so a later look at the tree would call it dirty).
    """
    path = OUT_DIR / f"{part}.json"
    old = json.loads(path.read_text()) if path.exists() and not force else {}
    same = old.get("n") == n and old.get("seed") == seed and old.get("variant") == VARIANTS[part]
    doc = old if same else {}
    doc.update(
        part=part,
        change=CHANGES[part],
        variant=VARIANTS[part],
        n=n,
        seed=seed,
        turbulence="moderate",
        iloads="nominal",
    )
    doc.setdefault("classes", {})
    todo = [c for c in CLASSES if c not in doc["classes"]]
    if not todo and "still_air" in doc:
        print(f"{part}: complete in {path.name}, not flown again (--force re-flies)")
        return doc
    OUT_DIR.mkdir(parents=True, exist_ok=True)
    doc["provenance"] = provenance
    with ProcessPoolExecutor(workers, initializer=_init, initargs=(part,)) as pool:
        if "still_air" not in doc:
            doc["still_air"] = next(pool.map(_fly, [("still air", seed, 0)]))
        for cls in todo:
            rows = list(pool.map(_fly, [(cls, seed, i) for i in range(n)], chunksize=4))
            doc["classes"][cls] = figures(rows)
            path.write_text(json.dumps(doc, indent=1, sort_keys=False) + "\n")
            f = doc["classes"][cls]
            print(f"{part} / {cls}: crash {f['crash_rate']:.3f}, non-ok {f['non_ok_rate']:.3f}")
    path.write_text(json.dumps(doc, indent=1, sort_keys=False) + "\n")
    return doc


def _fmt(v: float | None, spec: str) -> str:
    return "–" if v is None or (isinstance(v, float) and math.isnan(v)) else format(v, spec)


def render(parts: list[str], version: str | None = None) -> str:
    """The markdown table of the parts' files (those that exist), one row per class and part;
    STALE when a part was flown with a simulation version other than ``version`` (default:
    the current code's)."""
    docs = [json.loads((OUT_DIR / f"{p}.json").read_text()) for p in parts]
    docs = [d for d in docs if d.get("classes")]
    if not docs:
        return "_No guidance-study results yet: run `scripts/guidance_study.py`._\n"
    d0 = docs[0]
    prov = d0.get("provenance", {})
    stale = stale_note(
        [d.get("provenance", {}).get("simulation_version") for d in docs],
        version or simulation_version(),
    )
    lines = [
        *([stale, ""] if stale else []),
        f"Nominal i-loads, moderate turbulence, draws 0..{d0['n'] - 1} of seed {d0['seed']} of "
        f"each class (the same days for every part); commit {prov.get('commit', '')[:10]}, "
        f"simulation version {prov.get('simulation_version', '')}. Generated by "
        "`scripts/guidance_study.py` from `docs/results/guidance/*.json`.",
        "",
        "| part | change |",
        "|---|---|",
        *(f"| `{d['part']}` | {d['change']} |" for d in docs),
        "",
        "| day class | part | crash | not ok | sink p99 ft/s | KEAS mean | KEAS p99 "
        "| downrange p01 ft | p99 ft | n_z max p99 g |",
        "|---|---|---|---|---|---|---|---|---|---|",
    ]
    for cls in CLASSES:
        for d in docs:
            f = d["classes"].get(cls)
            if f is None:
                continue
            lines.append(
                f"| {cls} | `{d['part']}` | {100 * f['crash_rate']:.1f} % "
                f"| {100 * f['non_ok_rate']:.1f} % | {_fmt(f['sink_p99_fps'], '.1f')} "
                f"| {_fmt(f['keas_mean'], '.1f')} | {_fmt(f['keas_p99'], '.1f')} "
                f"| {_fmt(f['downrange_p01_ft'], '.0f')} | {_fmt(f['downrange_p99_ft'], '.0f')} "
                f"| {_fmt(f.get('nz_max_p99_g'), '.2f')} |"
            )
    lines += ["", "Still-air nominal flight (no dispersion):", ""]
    lines += [
        "| part | status | KEAS | sink ft/s | downrange ft | pitch deg |",
        "|---|---|---|---|---|---|",
    ]
    for d in docs:
        s = d.get("still_air")
        if s:
            lines.append(
                f"| `{d['part']}` | {s['status']} | {_fmt(s['keas'], '.1f')} "
                f"| {_fmt(s['sink_rate_fps'], '.2f')} | {_fmt(s['downrange_ft'], '.0f')} "
                f"| {_fmt(s['pitch_deg'], '.1f')} |"
            )
    return "\n".join(lines) + "\n"


def write_doc(table: str) -> None:
    """Put ``table`` between the markers of docs/twin.md (appends the block when missing)."""
    text = DOC.read_text()
    if BEGIN in text and END in text:
        text = replace_block(text, BLOCK, table)
    else:
        text = text.rstrip("\n") + "\n\n" + f"{BEGIN}\n{table}{END}" + "\n"
    DOC.write_text(text)


def main(argv: list[str] | None = None) -> int:
    """Entry point; returns the exit code."""
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--parts", nargs="+", default=list(VARIANTS), choices=list(VARIANTS))
    p.add_argument("--n", type=int, default=200, help="flights per class (default 200)")
    p.add_argument("--seed", type=int, default=0, help="seed of the draws (default 0)")
    p.add_argument("--workers", type=int, default=1, help="processes (default 1)")
    p.add_argument("--force", action="store_true", help="re-fly parts already complete")
    p.add_argument("--render-only", action="store_true", help="only re-render docs/twin.md")
    args = p.parse_args(argv)
    for name, v, lo in (
        ("--n", args.n, 1),
        ("--seed", args.seed, 0),
        ("--workers", args.workers, 1),
    ):
        if v < lo:
            print(f"guidance_study: {name}={v} must be >= {lo}", file=sys.stderr)
            return 2
    if not args.render_only:
        provenance = _provenance()
        for part in args.parts:
            run_part(part, args.n, args.seed, args.workers, args.force, provenance)
    write_doc(render([p for p in VARIANTS if (OUT_DIR / f"{p}.json").exists()]))
    print(f"rendered the guidance study into {DOC.relative_to(ROOT)}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
