"""SampledReference: the reference on its 2 ft x grid and ALIP's KEAS by height."""

from __future__ import annotations

import numpy as np
import pytest

from tests.twin.conftest import nominal_reference
from twin.guidance.reference import SampledReference


def at(fn, x_ft: float) -> float:
    return float(np.ravel(fn(x_ft))[0])


@pytest.fixture(scope="module")
def ref():
    return nominal_reference()


@pytest.fixture(scope="module")
def sampled(ref):
    return SampledReference(ref)


def test_sampled_reference_matches_the_reference(ref, sampled):
    x = np.linspace(float(ref.x_start_ft), float(ref.touchdown.x_ft), 7)
    for xi, h in zip(x, ref.altitude_ft(x), strict=True):
        i, f = sampled.index(float(xi))
        assert sampled.lerp(sampled.h, i, f) == pytest.approx(float(h), abs=0.05)


def test_index_is_clamped_to_the_grid(sampled):
    assert sampled.index(sampled.x0 - 100.0) == (0, 0.0)
    assert sampled.index(sampled.x0 + 1e9) == (sampled.n - 2, 1.0)
    i, f = sampled.index(sampled.x0 + 5.0)  # 2.5 grid steps of 2 ft
    assert (i, f) == (2, 0.5)
    assert SampledReference.lerp([1.0, 3.0, 7.0], 1, 0.25) == 4.0


def test_flare_speedbrake_reference_is_alip_keas_at_the_same_height(ref, sampled):
    x = np.linspace(ref.geometry.x_flare_ft + 100.0, ref.touchdown.x_ft - 50.0, 7)
    for xi in x:
        h = at(ref.altitude_ft, xi)
        assert sampled.keas_at_height(h) == pytest.approx(at(ref.speed_keas, xi), abs=0.05)
    # clamped below the runway and above the flare point
    assert sampled.keas_at_height(-3.0) == sampled.keas_at_h[0]
    assert sampled.keas_at_height(sampled.h_keas_top + 50.0) == sampled.keas_at_h[-1]
