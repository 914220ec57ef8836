"""Chance constraints of a robust landing query: one margin per landing requirement.

With ``robust.requirements`` (``--requirements default|FILE``) each member flight records what
the requirements read (:func:`sbo.landing.dispersed.record_outputs`: the Monte Carlo's 15
outputs and the draw's ``weight_lb``), and the query gets, per evaluated requirement r at level
p, the output ``cc_<r>``: the normalised margin (z units, >= 0: P(violate) <= 1 - p) of the
chance-constraint estimate (:mod:`sbo.problems.chance`, ``robust.estimator``) from its N flights:

* a flight that is not ``ok`` lacks every quantity, so it violates every requirement (the Monte
  Carlo's failed-flight rule, :mod:`sbo.landing.montecarlo.decide`) and counts as a failure;
* a ``window`` requirement is two sides (``q - lower`` and ``upper - q``) whose tail
  probabilities add; a ``max`` / ``min`` one has one side, its margin
  (:func:`sbo.landing.requirements.margin`, per-weight limits included);
* a requirement on a count (:data:`COUNT_QUANTITIES`: the bounce) is judged by its count;
* a requirement on a quantity no member records (``alpha_deg``, ``bounced``) gets no
  constraint, as the Monte Carlo leaves it ``not evaluated``.

The engine sees only the output names (:attr:`RobustLandingProblem.constraint_outputs`).
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np

from sbo.landing.requirements import Requirement, Requirements, flight_columns, margin
from sbo.problems.chance import ChanceEstimate, estimate
from sbo.problems.protocol import Outcome

__all__ = [
    "CC_PREFIX",
    "COUNT_QUANTITIES",
    "ChanceConstraints",
    "constraint_name",
    "member_flights",
    "sides",
]

#: Prefix of a chance-constraint output: ``cc_<requirement name>``.
CC_PREFIX = "cc_"
#: Quantities that count events: their requirement is judged by the count, not a normal tail.
COUNT_QUANTITIES: frozenset[str] = frozenset({"bounce_count", "bounced"})


def constraint_name(requirement: Requirement) -> str:
    """Output name of ``requirement``'s chance constraint: ``cc_<name>``."""
    return f"{CC_PREFIX}{requirement.name}"


def member_flights(outcomes: Sequence[Outcome], names: Sequence[str]) -> list[dict[str, Any]]:
    """One flight mapping per member (outputs by name, ``status``); not ``ok``: status only."""
    return [
        {**dict(zip(names, o.y, strict=True)), "status": "ok"} if o.ok else {"status": o.status}
        for o in outcomes
    ]


def sides(requirement: Requirement, flights: Sequence[dict[str, Any]]) -> list[np.ndarray]:
    """The members' margins of each side of ``requirement`` (NaN: the flight lacks it)."""
    r = requirement
    if r.sense != "window":
        return [margin(r, flights)]
    _, cols = flight_columns(flights, (r.quantity,))
    q = cols[r.quantity]
    return [q - r.lower, r.upper - q]


class ChanceConstraints:
    """The chance constraints of a robust landing query (module docstring).

    Parameters
    ----------
    requirements : Requirements
        The requirements judged.
    recorded : collection of str
        Quantities a member records (a requirement reading another gets no constraint).
    estimator : str
        One of :data:`sbo.problems.chance.ESTIMATORS`.
    """

    def __init__(self, requirements: Requirements, recorded: Any, estimator: str) -> None:
        self.requirements = requirements
        self.estimator = estimator
        self.evaluated = tuple(r for r in requirements if all(q in recorded for q in r.reads))
        self.names = tuple(constraint_name(r) for r in self.evaluated)

    def estimates(
        self, flights: Sequence[dict[str, Any]], estimator: str | None = None
    ) -> list[ChanceEstimate]:
        """One estimate per evaluated requirement, over the members' ``flights`` (with
        ``estimator``, default the configured one)."""
        name = estimator or self.estimator
        return [
            estimate(name, sides(r, flights), r.level, r.quantity in COUNT_QUANTITIES)
            for r in self.evaluated
        ]

    def margins(
        self, flights: Sequence[dict[str, Any]], estimator: str | None = None
    ) -> tuple[float, ...]:
        """The normalised margins (the ``cc_*`` outputs), one per evaluated requirement."""
        return tuple(e.margin for e in self.estimates(flights, estimator))

    def to_dict(self) -> dict[str, Any]:
        """Fingerprint form: the estimator and the requirement set judged."""
        return {"estimator": self.estimator, "requirements": self.requirements.to_dict()}
