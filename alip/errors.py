"""Exceptions raised by ALIP."""

from __future__ import annotations

__all__ = ["ILoadsError", "InfeasibleILoads"]


class ILoadsError(ValueError):
    """An i-load set is malformed: unknown or missing name, wrong type, non-finite or out of range.

    The message names the field, the value given and the allowed range.
    """

    def __init__(self, message: str, field: str | None = None) -> None:
        super().__init__(message)
        self.field = field


class InfeasibleILoads(ValueError):
    """In-bounds i-loads that admit no consistent reference trajectory.

    Attributes
    ----------
    condition : str
        Short machine-readable name of the violated condition, e.g. ``"no_junction"``,
        ``"flare_altitudes_out_of_order"``, ``"speedbrake_authority"``, ``"lift_coefficient"``.
    """

    def __init__(self, condition: str, message: str) -> None:
        super().__init__(f"{condition}: {message}")
        self.condition = condition
