"""The sensed-state record: what the flight software sees in one 25 Hz control cycle."""

from __future__ import annotations

__all__ = ["SensedState"]


class SensedState:
    """State of one control cycle, updated in place (a slotted record: cheap at 25 Hz).

    A mutable record with ``__slots__``, not a frozen dataclass: the loop fills the same
    instance ~2000 times a flight, and a new frozen instance per cycle costs several us.

    Attributes
    ----------
    t_s : float
        Flight time, s.
    x_ft, h_ft : float
        Main-gear runway x (past the threshold) and height above the runway, ft.
    y_ft : float
        Cross-track offset of the CG (east +), ft.
    h_cg_ft : float
        CG height above the runway, ft.
    hdot_fps, hdot_gear_fps : float
        Vertical speed of the CG and of the main gear, ft/s (up +).
    ydot_fps : float
        Cross-track (east) speed, ft/s.
    vg_fps, vt_fps : float
        Horizontal ground speed and true airspeed, ft/s.
    keas, qbar_psf : float
        Equivalent airspeed, kt, and dynamic pressure, psf.
    gamma_rad, theta_rad, phi_rad : float
        Flight-path angle, pitch and bank, rad.
    alpha_deg, beta_rad : float
        Angle of attack, deg, and sideslip, rad.
    p_rad_s, q_rad_s, r_rad_s : float
        Body rates, rad/s (true).
    nz_g : float
        Normal load factor at the CG, g (true).
    q_sensed_rad_s : float
        Gyro pitch rate with bending, notch-filtered, rad/s (what the DAP feeds back).
    nz_sensed_g : float
        Load factor blended ``twin.guidance.inner_loop.NZ_LEAD_FT`` ahead of the CG, with bending,
        notch-filtered, g (what the DAP feeds back).
    """

    __slots__ = (
        "t_s",
        "x_ft",
        "h_ft",
        "y_ft",
        "h_cg_ft",
        "hdot_fps",
        "hdot_gear_fps",
        "ydot_fps",
        "vg_fps",
        "vt_fps",
        "keas",
        "qbar_psf",
        "gamma_rad",
        "theta_rad",
        "phi_rad",
        "alpha_deg",
        "beta_rad",
        "p_rad_s",
        "q_rad_s",
        "r_rad_s",
        "nz_g",
        "q_sensed_rad_s",
        "nz_sensed_g",
    )

    def __init__(self, **values: float) -> None:
        for name in self.__slots__:
            setattr(self, name, values.pop(name, 0.0))
        if values:
            raise TypeError(f"SensedState has no field(s) {sorted(values)}")

    def __repr__(self) -> str:
        body = ", ".join(f"{n}={getattr(self, n)!r}" for n in self.__slots__)
        return f"SensedState({body})"
