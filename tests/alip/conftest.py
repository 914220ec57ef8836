"""Shared ALIP fixtures."""

from __future__ import annotations

import pytest

import alip


@pytest.fixture(scope="session")
def nominal_reference() -> alip.Reference:
    return alip.solve(alip.ILoads.nominal())
