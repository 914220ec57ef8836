"""The ALIP reference resampled for the 25 Hz guidance: scalar lookups in pure Python."""

from __future__ import annotations

from typing import Any

import numpy as np

__all__ = ["SampledReference"]


class SampledReference:
    """The reference resampled on a uniform x grid for fast scalar lookup (2 ft spacing).

    The alip samplers are vectorised numpy functions (~10 us a call); the twin needs scalars 25
    times a second, so it samples once and interpolates in pure Python.

    Parameters
    ----------
    reference : alip.Reference
        The planned trajectory (runway frame, main-gear x and h).
    dx_ft : float
        Grid spacing, ft.

    Attributes
    ----------
    x0, dx, inv_dx : float
        First grid x (3,000 ft before the start), spacing (ft) and its inverse (1/ft).
    n : int
        Number of grid points (to 6,000 ft past ALIP's touchdown).
    h, slope, curv, keas, sb : list of float
        On the grid: main-gear height (ft), path slope tan(gamma) (-), curvature h'' (1/ft),
        KEAS (kt) and speedbrake schedule (deg).
    h_keas_top : float
        Height of the flare point, ft (top of the by-height KEAS table).
    keas_at_h : list of float
        ALIP's KEAS by height from the flare on, 1 ft grid from 0 ft (kt).
    """

    def __init__(self, reference: Any, dx_ft: float = 2.0) -> None:
        x0 = float(reference.x_start_ft) - 3000.0
        x1 = float(reference.touchdown.x_ft) + 6000.0
        n = int((x1 - x0) / dx_ft) + 2
        x = x0 + dx_ft * np.arange(n)
        self.x0 = x0
        self.dx = dx_ft
        self.inv_dx = 1.0 / dx_ft
        self.n = n
        self.h = reference.altitude_ft(x).tolist()
        self.slope = np.tan(np.radians(reference.flight_path_deg(x))).tolist()
        self.curv = reference.curvature_per_ft(x).tolist()
        self.keas = reference.speed_keas(x).tolist()
        self.sb = reference.speedbrake_deg(x).tolist()
        # ALIP's KEAS by height from the flare on (h falls monotonically there), 1 ft grid
        xf = np.linspace(
            float(reference.geometry.x_flare_ft), float(reference.touchdown.x_ft), 4000
        )
        hf = reference.altitude_ft(xf)
        self.h_keas_top = float(hf[0])
        h_grid = np.arange(0.0, self.h_keas_top + 1.0)
        self.keas_at_h = np.interp(h_grid, hf[::-1], reference.speed_keas(xf)[::-1]).tolist()

    def index(self, x_ft: float) -> tuple[int, float]:
        """Grid index and fraction of ``x_ft`` (ft), clamped to the grid.

        Returns
        -------
        (i, f) : (int, float)
            x lies at ``x0 + (i + f) dx``, ``0 <= f <= 1``.
        """
        u = (x_ft - self.x0) * self.inv_dx
        if u <= 0.0:
            return 0, 0.0
        i = int(u)
        if i >= self.n - 1:
            return self.n - 2, 1.0
        return i, u - i

    def keas_at_height(self, h_ft: float) -> float:
        """ALIP's KEAS where the reference passes height ``h_ft`` (after the flare point; kt)."""
        if h_ft <= 0.0:
            return self.keas_at_h[0]
        if h_ft >= self.h_keas_top:
            return self.keas_at_h[-1]
        i = int(h_ft)
        a = self.keas_at_h[i]
        return a + (h_ft - i) * (self.keas_at_h[i + 1] - a)

    @staticmethod
    def lerp(arr: list[float], i: int, f: float) -> float:
        """Linear interpolation in a sampled list at grid index ``i``, fraction ``f``."""
        a = arr[i]
        return a + f * (arr[i + 1] - a)
