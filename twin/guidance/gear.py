"""Gear logic: the landing gear is commanded down at ALIP's h_gear and stays down."""

from __future__ import annotations

__all__ = ["GearLogic"]


class GearLogic:
    """The gear command of one flight (0 up, 1 down; latched down).

    Parameters
    ----------
    h_gear_ft : float
        Main-gear height at which the gear goes down, ft (ALIP's i-load).

    Attributes
    ----------
    cmd : float
        The gear command, 0 (up) or 1 (down).
    """

    def __init__(self, h_gear_ft: float) -> None:
        self.h_gear = h_gear_ft
        self.cmd = 0.0

    def command(self, h_ft: float) -> float:
        """The cycle's gear command at guidance height ``h_ft`` (ft; 0 on the runway)."""
        if h_ft <= self.h_gear:
            self.cmd = 1.0
        return self.cmd
