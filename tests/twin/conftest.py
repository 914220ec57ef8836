"""Shared flights for the twin tests: each distinct (vehicle, disturbances) is flown once."""

from __future__ import annotations

from functools import cache

import pytest

import alip
import twin


@cache
def nominal_reference() -> alip.Reference:
    return alip.solve(alip.ILoads.nominal())


NOMINAL = twin.Vehicle()
ON = twin.Disturbances()
OFF = twin.Disturbances.off()


@cache
def flight(vehicle: twin.Vehicle = NOMINAL, dist: twin.Disturbances = ON):
    """Cached nominal-reference flight (frozen dataclasses are hashable)."""
    return twin.fly(nominal_reference(), vehicle=vehicle, disturbances=dist, log=True)


@pytest.fixture(scope="session")
def ref() -> alip.Reference:
    return nominal_reference()


@pytest.fixture(scope="session")
def nominal():
    """Nominal i-loads, nominal vehicle, flex and slosh on (the default twin)."""
    return flight()


@pytest.fixture(scope="session")
def rigid():
    """Nominal flight with flex, slosh and wind off (ALIP's assumptions)."""
    return flight(twin.Vehicle(), OFF)
