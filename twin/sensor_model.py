"""Sensor errors applied in flight: what the guidance reads instead of the true state.

Guidance and control (:class:`twin.guidance.Tracker`) read, from the
:class:`~twin.state.SensedState` of a cycle, the main-gear height ``h_ft`` (radar altitude),
the equivalent airspeed ``keas`` (air data), the sensed load factor ``nz_sensed_g``
(accelerometer) and pitch rate ``q_sensed_rad_s`` (rate gyro). :meth:`SensorModel.corrupt`
adds the biases and one white-noise sample per cycle to those four fields and returns the true
values, which :meth:`SensorModel.restore` puts back after the tracker has run, so limit checks,
the flight log and the touchdown outputs stay true.

The noise is drawn once per flight, up front, from ``SensorErrors.seed`` (one row per 25 Hz
cycle): the same seed gives the same flight.
"""

from __future__ import annotations

import math

import numpy as np

from twin.day import SensorErrors
from twin.state import SensedState

__all__ = ["SensorModel"]

_D2R = math.pi / 180.0


class SensorModel:
    """The errors of one flight.

    Parameters
    ----------
    errors : SensorErrors
        Biases, noise levels and seed.
    n_cycles : int
        Control cycles to draw noise for (beyond them the noise repeats from the start).
    """

    def __init__(self, errors: SensorErrors, n_cycles: int) -> None:
        rng = np.random.Generator(np.random.PCG64(errors.seed))
        z = rng.standard_normal((3, max(int(n_cycles), 1)))
        self.h_noise = (errors.altitude_noise_ft * z[0]).tolist()
        self.nz_noise = (errors.nz_noise_g * z[1]).tolist()
        self.q_noise = (errors.q_noise_dps * _D2R * z[2]).tolist()
        self.h_bias = errors.altitude_bias_ft
        self.keas_bias = errors.airspeed_bias_kt
        self.nz_bias = errors.nz_bias_g
        self.q_bias = errors.q_bias_dps * _D2R
        self.n = len(self.h_noise)
        self.k = 0

    def corrupt(self, s: SensedState) -> tuple[float, float, float, float]:
        """Replace the sensed fields of ``s`` by what the sensors read; return the true ones."""
        k = self.k % self.n
        self.k += 1
        true = (s.h_ft, s.keas, s.nz_sensed_g, s.q_sensed_rad_s)
        s.h_ft = true[0] + self.h_bias + self.h_noise[k]
        s.keas = true[1] + self.keas_bias
        s.nz_sensed_g = true[2] + self.nz_bias + self.nz_noise[k]
        s.q_sensed_rad_s = true[3] + self.q_bias + self.q_noise[k]
        return true

    @staticmethod
    def restore(s: SensedState, true: tuple[float, float, float, float]) -> None:
        """Put the true values back into ``s``."""
        s.h_ft, s.keas, s.nz_sensed_g, s.q_sensed_rad_s = true
