"""Exact zero-order-hold step of a damped linear oscillator (shared by flex and slosh)."""

from __future__ import annotations

import math

__all__ = ["oscillator_step", "free_response"]


def oscillator_step(
    x: float, v: float, u: float, omega: float, zeta: float, h: float
) -> tuple[float, float]:
    """Advance ``x'' + 2 zeta omega x' + omega^2 x = u`` by ``h`` with ``u`` held constant.

    Parameters
    ----------
    x, v : float
        Displacement and rate at the start of the step.
    u : float
        Forcing (acceleration units), constant over the step.
    omega : float
        Natural frequency, rad/s (> 0).
    zeta : float
        Damping ratio, 0 <= zeta < 1.
    h : float
        Step, s.

    Returns
    -------
    (x, v) after the step (exact for the piecewise-constant forcing).
    """
    xp = u / (omega * omega)
    sigma = zeta * omega
    wd = omega * math.sqrt(1.0 - zeta * zeta)
    e = math.exp(-sigma * h)
    c = math.cos(wd * h)
    s = math.sin(wd * h)
    dx = x - xp
    x_new = xp + e * ((c + sigma / wd * s) * dx + s / wd * v)
    v_new = e * (-(omega * omega) / wd * s * dx + (c - sigma / wd * s) * v)
    return x_new, v_new


def free_response(x0: float, omega: float, zeta: float, t: float) -> float:
    """Analytic free response x(t) from rest at ``x0``: the reference the models are tested on."""
    sigma = zeta * omega
    wd = omega * math.sqrt(1.0 - zeta * zeta)
    return x0 * math.exp(-sigma * t) * (math.cos(wd * t) + sigma / wd * math.sin(wd * t))
