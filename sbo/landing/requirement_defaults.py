"""The default landing requirements: values, levels and public sources (docs/requirements.md).

Every number is either from a public source named in the requirement's ``source`` or marked
"project's choice" with the reason. The runway-dependent bounds (touchdown zone, crossrange,
rollout) are computed from a :class:`twin.Runway` so a different runway moves them with it.
"""

from __future__ import annotations

from typing import Any

from sbo.landing.requirement_model import LEVEL_3SIGMA, Requirement

__all__ = [
    "AIM_MIN_FT",
    "BRAKE_ENERGY_FTLB",
    "BRAKE_ENERGY_PER_BRAKE_FTLB",
    "N_BRAKES",
    "CROSSRANGE_MARGIN_FT",
    "DEROTATION_RATE_DPS",
    "KEAS_LEVEL",
    "KEAS_WINDOW",
    "NZ_LIMIT_G",
    "ROLLOUT_MARGIN_FT",
    "SINK_PER_WEIGHT",
    "TAIL_SCRAPE_DEG",
    "TYRE_SPEED_KT",
    "default_requirements",
]

_JSC = "JSC-07700 Vol. X (NASM.2014.0025 transcription, Smithsonian)"

#: Main-gear sink-rate limit, (landing weight lb, ft/s): 9.6 up to 211 klb, 6 at 240 klb (the
#: source says "~212 klb"; 211 klb is the twin's crash check, twin.limits.sink_limit_fps).
SINK_PER_WEIGHT: tuple[tuple[float, float], ...] = ((211_000.0, 9.6), (240_000.0, 6.0))
#: Pitch attitude at touchdown at which the tail scrapes, deg.
TAIL_SCRAPE_DEG = 15.0
#: Main-gear tyre speed rating (ground speed), kt.
TYRE_SPEED_KT = 225.0
#: Touchdown at least this far past the threshold (high-wind aim point), ft.
AIM_MIN_FT = 1_000.0
#: Crossrange margin inside the runway half-width: the wing-tip half-span (hv.xml 468 in), ft.
CROSSRANGE_MARGIN_FT = 39.0
#: Peak normal load factor in the flare (the one ALIP plans to: a reference above it is
#: infeasible), g.
NZ_LIMIT_G = 2.5
#: Peak nose-down pitch rate from derotation start to nose-gear contact, deg/s.
DEROTATION_RATE_DPS = 2.0
#: Touchdown speed target window, KEAS, and its level (a target, not a structural limit).
KEAS_WINDOW = (185.0, 196.0)
KEAS_LEVEL = 0.95
#: Runway to be left at the stop (nominal end of mission), ft.
ROLLOUT_MARGIN_FT = 3_000.0
#: Brake energy limit per brake (nominal), ft*lb, and the main-gear brakes that share the
#: vehicle's brake energy (one per main-gear wheel, two wheels on each main gear). The limit is
#: read per brake: the whole vehicle's kinetic energy at the 140 kt brake-on speed is about
#: 180 M ft*lb at 211,000 lb, which every landing before the drag chute (1992) put mostly into
#: the brakes, so 42 M ft*lb cannot be the vehicle's total.
BRAKE_ENERGY_PER_BRAKE_FTLB = 42.0e6
N_BRAKES = 4
#: The vehicle-total limit the requirement reads (an even share per brake: the project's
#: reading; differential braking for steering loads one side more).
BRAKE_ENERGY_FTLB = N_BRAKES * BRAKE_ENERGY_PER_BRAKE_FTLB


def default_requirements(runway: Any = None) -> tuple[Requirement, ...]:
    """The default requirements on ``runway`` (:class:`twin.Runway`, default the orbiter's):
    the touchdown's, then the runway's and the rollout's."""
    if runway is None:
        from twin.runway import Runway

        runway = Runway()
    return _touchdown() + _runway_and_rollout(runway)


def _touchdown() -> tuple[Requirement, ...]:
    """Sink rate, tail scrape, tyre speed, bounce, load factor, touchdown speed, derotation."""
    R = Requirement
    return (
        R(
            "sink_rate",
            "sink_rate_fps",
            "max",
            per_weight=SINK_PER_WEIGHT,
            level=LEVEL_3SIGMA,
            description="sink rate at first main-gear contact <= the structural limit at the "
            "flown weight (ft/s)",
            source="Crew Operations Manual sec. 2.14 [unconfirmed]; breakpoint 211,000 lb: "
            f"nominal landing weight, {_JSC} p.107",
        ),
        R(
            "tail_scrape",
            "pitch_deg",
            "max",
            limit=TAIL_SCRAPE_DEG,
            description="pitch attitude at touchdown <= the tail-scrape attitude (deg)",
            source="FGMEMBERS/SpaceShuttle Nasal/limits.nas (a simulator's modelled limit)",
        ),
        R(
            "tyre_speed",
            "horizontal_velocity_kt",
            "max",
            limit=TYRE_SPEED_KT,
            description="ground speed at touchdown <= the main-gear tyre rating (kt)",
            source="flightglobal.com, 'Goodrich to develop new Shuttle wheel' (press)",
        ),
        R(
            "no_bounce",
            "bounce_count",
            "max",
            limit=0.0,
            description="the main gear stays on the ground after the first contact (no "
            "airborne spell > 0.2 s)",
            source="project's choice: a bounce is a second, unplanned touchdown",
        ),
        R(
            "load_factor",
            "nz_flare_max_g",
            "max",
            limit=NZ_LIMIT_G,
            description="peak normal load factor in the flare (flare start to first main-gear "
            "contact, the touchdown impact excluded) <= the load factor ALIP plans to (g)",
            source="project's choice: ALIP's load_factor feasibility limit",
        ),
        R(
            "derotation_rate",
            "derotation_rate_dps",
            "max",
            limit=DEROTATION_RATE_DPS,
            description="peak nose-down pitch rate from derotation start to nose-gear contact "
            "<= 2 deg/s (deg/s)",
            source="FGMEMBERS/SpaceShuttle Nasal/limits.nas (a simulator's modelled limit)",
        ),
        R(
            "touchdown_speed",
            "keas",
            "window",
            lower=KEAS_WINDOW[0],
            upper=KEAS_WINDOW[1],
            level=KEAS_LEVEL,
            description="equivalent airspeed at touchdown in the target window (kt)",
            source="NASA landing pages (e.g. amsat.org sarex/200612); level: project's choice",
        ),
    )


def _runway_and_rollout(runway: Any) -> tuple[Requirement, ...]:
    """Touchdown zone, crossrange, rollout distance, brake energy on ``runway``."""
    half = 0.5 * runway.width_ft
    R = Requirement
    return (
        R(
            "touchdown_zone",
            "downrange_ft",
            "window",
            lower=max(AIM_MIN_FT, runway.zone_start_ft),
            upper=runway.zone_end_ft,
            description="main-gear touchdown >= 1,000 ft past the threshold and inside the "
            "runway's touchdown zone (ft)",
            source=f"{_JSC} p.89 (>= 1,000 ft); zone end: twin.Runway",
        ),
        R(
            "crossrange",
            "crossrange_ft",
            "window",
            lower=-(half - CROSSRANGE_MARGIN_FT),
            upper=half - CROSSRANGE_MARGIN_FT,
            description="|crossrange| <= runway half-width minus the wing-tip half-span (ft)",
            source="project's choice: twin.Runway width (KSC SLF 300 ft) and hv.xml wing tips",
        ),
        R(
            "rollout",
            "rollout_ft",
            "max",
            limit=runway.length_ft - ROLLOUT_MARGIN_FT,
            limit_minus="downrange_ft",
            description="rollout (main-gear contact to stop: flown to nose-gear contact, then "
            "the braking model with the drag chute) <= runway left after touchdown minus 3,000 ft (ft)",
            source=f"{_JSC} p.89 (3,000 ft nominal margin); length: twin.Runway",
        ),
        R(
            "brake_energy",
            "brake_energy_ftlb",
            "max",
            limit=BRAKE_ENERGY_FTLB,
            description="brake energy of the braking model (all brakes, drag chute) "
            "<= 4 brakes x 42 M ft*lb (nominal, per brake) (ft*lb)",
            source=f"{_JSC} p.89 (42 M ft*lb); per brake, 4 main-gear brakes: Shuttle Crew "
            "Operations Manual sec. 2.14 (each main-gear wheel has a brake); the per-brake "
            "reading and the even share: project's choice",
        ),
    )
