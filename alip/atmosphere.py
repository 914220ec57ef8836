"""U.S. Standard Atmosphere (1976 = 1962 below 36 kft) troposphere, the model JSBSim uses.

The functions use arithmetic only, so they accept floats, numpy arrays and casadi expressions.
"""

from __future__ import annotations

__all__ = [
    "RHO0_SLUG_FT3",
    "G_FPS2",
    "KT_PER_FPS",
    "density_ratio",
    "speed_of_sound_fps",
    "keas_from_qbar",
]

RHO0_SLUG_FT3 = 0.0023768924
G_FPS2 = 32.174049
KT_PER_FPS = 1.0 / 1.6878099
_LAPSE_PER_FT = 6.8755856e-6
_A0_FPS = 1116.4505
_EXPONENT = 4.2558797


def _theta(h_ft):
    return 1.0 - _LAPSE_PER_FT * h_ft


def density_ratio(h_ft):
    """σ = ρ/ρ0 at geopotential height h (ft), troposphere."""
    return _theta(h_ft) ** _EXPONENT


def speed_of_sound_fps(h_ft):
    """Speed of sound, ft/s."""
    return _A0_FPS * _theta(h_ft) ** 0.5


def keas_from_qbar(qbar_psf):
    """Equivalent airspeed (kt) from dynamic pressure (psf)."""
    return (2.0 * qbar_psf / RHO0_SLUG_FT3) ** 0.5 * KT_PER_FPS
