"""The sensed-state record: what the flight software sees in one 25 Hz control cycle."""

from __future__ import annotations

__all__ = ["SensedState"]


class SensedState:
    """State of one control cycle, updated in place (a slotted record: cheap at 25 Hz).

    Attributes (all float)
    ----------------------
    t_s : flight time, s.
    x_ft, h_ft : main-gear runway x (past the threshold) and height above the runway, ft.
    y_ft : cross-track offset of the CG (east +), ft.
    h_cg_ft : CG height above the runway, ft.
    hdot_fps, hdot_gear_fps : vertical speed of the CG and of the main gear, ft/s (up +).
    ydot_fps : cross-track (east) speed, ft/s.
    vg_fps, vt_fps : horizontal ground speed and true airspeed, ft/s.
    keas, qbar_psf : equivalent airspeed, kt, and dynamic pressure, psf.
    gamma_rad, theta_rad, phi_rad : flight-path angle, pitch and bank, rad.
    alpha_deg, beta_rad : angle of attack, deg, and sideslip, rad.
    p_rad_s, q_rad_s, r_rad_s : body rates, rad/s (true).
    nz_g : normal load factor at the CG, g (true).
    q_sensed_rad_s : gyro pitch rate with bending, notch-filtered, rad/s.
    nz_sensed_g : load factor blended ``guidance.NZ_LEAD_FT`` ahead, with bending, notch-filtered, g.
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
