"""The landing problem: i-loads -> ALIP reference trajectory -> digital-twin flight -> touchdown.

Inputs are the 13 i-loads (``alip.ILoads.names()``, boxes ``alip.ILoads.bounds()``); outputs are
``sink_rate_fps`` (positive down), ``horizontal_velocity_kt`` and ``downrange_ft`` at first
main-gear contact. ALIP always plans with the nominal vehicle data (the designer's knowledge);
the twin flies ``vehicle`` (possibly with perturbed aerodynamics) under ``disturbances``.

Default objective (README, "Objective"): targets sink 2 ft/s, horizontal velocity 195 kt,
downrange 2500 ft; scales 0.5 ft/s, 5 kt, 500 ft (twice the goal tolerances, so an output at the
edge of its tolerance contributes ``weight/2``); weights 2 (sink), 1 (velocity), 0.1 (downrange);
alpha 1 on the normalised bound violation. Goal tolerances: 0.25 ft/s, 2 kt, 250 ft.
"""

from __future__ import annotations

import time
from typing import Any

import numpy as np

from sbo.objective import Objective
from sbo.problems.protocol import STATUSES, Outcome, bounds_array

__all__ = ["LANDING_OUTPUTS", "LandingProblem", "parse_aero", "simulation_version"]

LANDING_OUTPUTS: tuple[str, ...] = ("sink_rate_fps", "horizontal_velocity_kt", "downrange_ft")
LANDING_TARGETS: dict[str, float] = {
    "sink_rate_fps": 2.0,
    "horizontal_velocity_kt": 195.0,
    "downrange_ft": 2500.0,
}
LANDING_SCALES: dict[str, float] = {
    "sink_rate_fps": 0.5,
    "horizontal_velocity_kt": 5.0,
    "downrange_ft": 500.0,
}
LANDING_WEIGHTS: dict[str, float] = {
    "sink_rate_fps": 2.0,
    "horizontal_velocity_kt": 1.0,
    "downrange_ft": 0.1,
}
LANDING_TOLERANCES: dict[str, float] = {
    "sink_rate_fps": 0.25,
    "horizontal_velocity_kt": 2.0,
    "downrange_ft": 250.0,
}
AERO_KEYS: tuple[str, ...] = ("drag", "lift", "pitch_moment")


def simulation_version() -> str:
    """SHA-256 (16 hex digits) of the code and data behind a landing evaluation.

    Covers every ``.py`` file of the ``alip`` and ``twin`` packages and every ``.xml`` file of the
    shipped vehicle models, in a fixed order.
    """
    import hashlib
    from pathlib import Path

    import aircraft
    import alip
    import twin

    digest = hashlib.sha256()
    roots = [(Path(alip.__file__).parent, "*.py"), (Path(twin.__file__).parent, "*.py")]
    roots.append((Path(aircraft.__file__).parent, "*/*.xml"))
    for root, pattern in roots:
        for path in sorted(root.glob(pattern)):
            digest.update(path.relative_to(root.parent).as_posix().encode())
            digest.update(path.read_bytes())
    return digest.hexdigest()[:16]


def parse_aero(text: str) -> dict[str, float]:
    """Parse ``"drag=1.11,lift=0.99,pitch_moment=1.13"`` into a dict of positive scale factors.

    Raises
    ------
    ValueError
        Unknown key, missing ``=``, non-numeric or non-positive value (the message names it).
    """
    out: dict[str, float] = {}
    for part in (p.strip() for p in text.split(",")):
        if not part:
            continue
        key, sep, value = part.partition("=")
        key = key.strip()
        if not sep:
            raise ValueError(f"--aero item {part!r} must look like key=value (keys: {AERO_KEYS})")
        if key not in AERO_KEYS:
            raise ValueError(f"--aero key {key!r} unknown; known: {', '.join(AERO_KEYS)}")
        try:
            v = float(value)
        except ValueError:
            raise ValueError(f"--aero {key}={value!r} is not a number") from None
        if key in out:
            raise ValueError(f"--aero key {key!r} given twice")
        if not (v > 0 and np.isfinite(v)):
            raise ValueError(f"--aero {key}={v} must be a positive finite scale factor")
        out[key] = v
    if not out:
        raise ValueError("--aero needs at least one key=value (keys: drag, lift, pitch_moment)")
    return out


class LandingProblem:
    """:class:`sbo.Problem` wiring ``ILoads -> alip.solve -> twin.fly``.

    Parameters
    ----------
    vehicle : twin.Vehicle, optional
        Vehicle flown by the twin (default ``twin.Vehicle()``).
    disturbances : twin.Disturbances, optional
        Disturbance settings of the twin (default ``twin.Disturbances()``).
    """

    problem_id = "landing"
    output_names = LANDING_OUTPUTS
    default_tolerances = LANDING_TOLERANCES

    def __init__(self, vehicle: Any = None, disturbances: Any = None) -> None:
        from alip import ILoads

        self.vehicle = vehicle
        self.disturbances = disturbances
        self.input_names = tuple(ILoads.names())
        self.bounds = bounds_array(ILoads.bounds(), self.input_names)
        self.nominal = np.asarray(ILoads.nominal().to_vector(), dtype=float)

    def default_objective(self) -> Objective:
        """The README's landing objective."""
        return Objective.from_mapping(
            self.output_names, LANDING_TARGETS, LANDING_SCALES, LANDING_WEIGHTS, alpha=1.0
        )

    def fingerprint_extra(self) -> dict[str, Any]:
        """What besides the boxes must match on ``--resume``.

        Includes :func:`simulation_version`, so a store written by another version of ALIP, the
        twin or the vehicle model is refused instead of silently mixing evaluations.
        """
        return {
            "vehicle": repr(self.vehicle),
            "disturbances": repr(self.disturbances),
            "simulation_version": simulation_version(),
        }

    def evaluate(self, x: np.ndarray) -> Outcome:
        """Plan with ALIP and fly with the twin; never raises."""
        t0 = time.perf_counter()
        try:
            import twin
            from alip import ILoads, InfeasibleILoads, solve

            try:
                reference = solve(ILoads.from_vector(np.asarray(x, dtype=float)))
            except InfeasibleILoads as exc:
                return Outcome.failure("infeasible", str(exc), time.perf_counter() - t0)
            kwargs: dict[str, Any] = {}
            if self.vehicle is not None:
                kwargs["vehicle"] = self.vehicle
            if self.disturbances is not None:
                kwargs["disturbances"] = self.disturbances
            td = twin.fly(reference, **kwargs)
        except Exception as exc:  # noqa: BLE001 - every failure becomes a stored outcome
            return Outcome.failure(
                "error", f"{type(exc).__name__}: {exc}", time.perf_counter() - t0
            )
        status = td.status if td.status in STATUSES else "error"
        y = (td.sink_rate_fps, td.horizontal_velocity_kt, td.downrange_ft)
        if any(v is None for v in y):
            return Outcome.failure(status if status != "ok" else "error", td.reason, td.wall_s)
        reason = (
            td.reason
            if status in STATUSES and td.status in STATUSES
            else f"{td.status}: {td.reason}"
        )
        return Outcome(y, status=status, reason=reason, wall_s=time.perf_counter() - t0)

    def __repr__(self) -> str:
        return f"LandingProblem(vehicle={self.vehicle!r}, disturbances={self.disturbances!r})"
