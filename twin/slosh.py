"""Residual-propellant slosh: the first longitudinal mode as a spring-mass (pendulum analogue).

The sloshing mass m1 (part of the 2,500 lb residual OMS propellant point mass in hv.xml) moves by
xi (ft, + forward) relative to its rest position at the tank station, driven by the body-x
specific force f_x (what an accelerometer reads):

    xi'' + 2 zeta w xi' + w^2 xi = -f_x ,   w^2 = w_1g^2 * n_z   (pendulum: restoring from the
                                                              apparent gravity n_z g)

Because the JSBSim model carries m1 rigidly at the tank, the twin feeds back the difference
between the real and the rigid reaction:

* force on the vehicle at the tank, body x:  F_x = -m1 xi''            (lbf),
* pitching moment of the displaced mass:     M_y = -xi m1 g n_z       (lb ft, nose up +).

Numbers: residual OMS/RCS propellant ~1-2.5 klb at landing (NASA Shuttle Reference Manual, OMS
propellant storage and gauging); OMS tank longitudinal mode 0.29-0.65 Hz with the screen
bulkhead limiting the length to ~1.2 m, and at low fill nearly all liquid participates
(m1/m -> 0.8) (pendulum analogues of NASA SP-106, Abramson 1966, and Dodge 2000, "The New
Dynamic Behavior of Liquids in Moving Containers", SwRI); damping with screens/galleries
0.01-0.05 (unverified).  Derivation: docs/vehicle-data.md section 7.
Defaults: m1 = 2,000 lb, 0.45 Hz at 1 g, zeta 0.02.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from twin.oscillator import oscillator_step

__all__ = ["SloshParams", "Slosh"]

_G = 32.174049


@dataclass(frozen=True)
class SloshParams:
    """Parameters of the slosh mode.

    Attributes
    ----------
    mass_lb : float
        Sloshing mass m1, lb (0-2,500: at most the residual point mass in hv.xml).
    freq_hz : float
        Natural frequency at 1 g apparent gravity, Hz (0.05-3).
    zeta : float
        Damping ratio (0.001-0.5).
    x_in, z_in : float
        Tank (slosh-mass rest) station, structural in (OMS pods ~Xo 1350, Zo 460).
    travel_ft : float
        Largest excursion of the slosh mass, ft (half the ~1.2 m screen-bounded compartment);
        beyond it the liquid lies against the bulkhead (position clamped, outward rate zeroed).
    """

    mass_lb: float = 2000.0
    freq_hz: float = 0.45
    zeta: float = 0.02
    x_in: float = 1350.0
    z_in: float = 460.0
    travel_ft: float = 2.0

    def __post_init__(self) -> None:
        checks = {
            "mass_lb": (0.0, 2500.0),
            "freq_hz": (0.05, 3.0),
            "zeta": (0.001, 0.5),
            "travel_ft": (0.1, 20.0),
        }
        for name, (lo, hi) in checks.items():
            v = getattr(self, name)
            if not isinstance(v, int | float) or not math.isfinite(v) or not lo <= v <= hi:
                raise ValueError(f"SloshParams.{name}={v!r} is out of range [{lo}, {hi}]")

    @property
    def omega_1g_rad_s(self) -> float:
        """Natural frequency at 1 g, rad/s."""
        return 2.0 * math.pi * self.freq_hz


class Slosh:
    """State of the slosh mass during one flight (xi ft forward, xi' ft/s)."""

    __slots__ = (
        "p",
        "xi",
        "xi_dot",
        "xi_ddot",
        "_m",
        "_w1",
        "_z",
        "_nz",
        "_travel",
        "_cache",
        "_last_k",
        "_last_h",
        "_last_m",
    )

    def __init__(self, params: SloshParams) -> None:
        self.p = params
        self._m = params.mass_lb / _G
        self._w1 = params.omega_1g_rad_s
        self._z = params.zeta
        self._nz = 1.0
        self._travel = params.travel_ft
        self._cache: dict[tuple[int, float], tuple[float, float, float, float, float]] = {}
        self._last_k = -1 << 62  # key and matrix of the last step (none yet)
        self._last_h = math.nan
        self._last_m = (0.0, 0.0, 0.0, 0.0, 0.0)
        self.xi = 0.0
        self.xi_dot = 0.0
        self.xi_ddot = 0.0

    def omega(self, nz_g: float) -> float:
        """Frequency at apparent gravity nz (floored at 0.05 g), rad/s."""
        return self._w1 * math.sqrt(max(nz_g, 0.05))

    def settle(self, fx_fps2: float, nz_g: float) -> None:
        """Start at the equilibrium offset under a steady specific force."""
        w = self.omega(nz_g)
        self._nz = nz_g
        self.xi = max(-self._travel, min(self._travel, -fx_fps2 / (w * w)))
        self.xi_dot = 0.0
        self.xi_ddot = 0.0

    def step(self, fx_fps2: float, nz_g: float, h_s: float) -> tuple[float, float]:
        """Advance by ``h_s`` under body-x specific force ``fx_fps2`` and load factor ``nz_g``.

        The frequency follows n_z in steps of 0.005 g (transition matrices cached per step).

        Returns
        -------
        (force_x_lbf, moment_lbft)
            The new :meth:`force_x_lbf` and :meth:`moment_lbft` (same expressions).
        """
        k = round(nz_g * 200.0)
        if k == self._last_k and h_s == self._last_h:  # same step as last cycle: no dict lookup
            m = self._last_m
        else:
            key = (k, h_s)
            m = self._cache.get(key)
            if m is None:
                w = self.omega(k / 200.0)
                a, b = oscillator_step(1.0, 0.0, 0.0, w, self._z, h_s)
                c, d = oscillator_step(0.0, 1.0, 0.0, w, self._z, h_s)
                m = self._cache[key] = (a, c, b, d, w)
            self._last_k, self._last_h, self._last_m = k, h_s, m
        a, c, b, d, w = m
        self._nz = nz_g
        u = -fx_fps2
        xp = u / (w * w)
        dx = self.xi - xp
        xi = xp + a * dx + c * self.xi_dot
        v = b * dx + d * self.xi_dot
        lim = self._travel
        if xi > lim:
            xi, v = lim, min(v, 0.0)
        elif xi < -lim:
            xi, v = -lim, max(v, 0.0)
        self.xi, self.xi_dot = xi, v
        self.xi_ddot = xi_ddot = u - 2.0 * self._z * w * v - w * w * xi
        mass = self._m
        return -mass * xi_ddot, -xi * mass * _G * nz_g

    def force_x_lbf(self) -> float:
        """Reaction on the vehicle along body x (forward +), lbf."""
        return -self._m * self.xi_ddot

    def moment_lbft(self) -> float:
        """Pitching moment of the displaced mass about the rigid position, lb ft (nose up +)."""
        return -self.xi * self._m * _G * self._nz
