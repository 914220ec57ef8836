"""What is known of a landing day before the approach: the weight and the wind forecast.

An i-load schedule (the orbiter's weight-dependent i-load sets and wind-dependent aim point) may
read only what is known when the i-loads are chosen: :data:`KNOWN_BEFORE_APPROACH`. The landing
weight is known; the headwind is known through its forecast, the flown headwind plus the draw's
``headwind_forecast_error_kt`` (:mod:`twin.dispersion_sources`, docs/dispersions.md "Forecast
error"). The error changes no flight: it is the part of the wind a schedule cannot know.
"""

from __future__ import annotations

from collections.abc import Mapping

from twin.dispersion_sources import WIND_LIMITS_KT

__all__ = ["KNOWN_BEFORE_APPROACH", "known_before_approach"]

#: What is known of a day before the approach, the quantities an i-load schedule may read: the
#: landing weight (exact) and the forecast headwind (:func:`known_before_approach`).
KNOWN_BEFORE_APPROACH: tuple[str, ...] = ("weight_lb", "headwind_kt")


def known_before_approach(values: Mapping[str, float]) -> dict[str, float]:
    """The day's quantities known before the approach, from a draw's ``values``.

    ``weight_lb`` is the drawn weight (the landing weight is known); ``headwind_kt`` is the
    forecast: the drawn (flown) headwind plus ``headwind_forecast_error_kt``, clipped to the
    landing wind limits (a forecast beyond them would wave the landing off, and the days of a
    set lie within them). The error does not change the flight; it is the part of the wind a
    schedule cannot know.

    Examples
    --------
    >>> known_before_approach(
    ...     {"weight_lb": 2.1e5, "headwind_kt": 23.0, "headwind_forecast_error_kt": 4.0}
    ... )
    {'weight_lb': 210000.0, 'headwind_kt': 25.0}
    """
    lo, hi = WIND_LIMITS_KT["headwind_kt"]
    forecast = float(values["headwind_kt"]) + float(values["headwind_forecast_error_kt"])
    return {"weight_lb": float(values["weight_lb"]), "headwind_kt": min(max(forecast, lo), hi)}
