"""The twin flies feasible i-load sets across the box without diverging."""

from __future__ import annotations

import numpy as np
import pytest

import alip
import twin


def _feasible_references(n: int, seed: int):
    rng = np.random.default_rng(seed)
    bounds = alip.ILoads.bounds()
    refs, tries = [], 0
    while len(refs) < n and tries < 20 * n:
        tries += 1
        x = {k: float(rng.uniform(*bounds[k])) for k in alip.ILoads.names()}
        try:
            refs.append(alip.solve(alip.ILoads.from_dict(x)))
        except alip.InfeasibleILoads:
            continue
    return refs


#: References whose circle-exponential junction asks for more than this (ALIP's nz_max_g) cannot
#: be followed by the tracker (its increment is limited to 1 g): they land, but not where ALIP says.
FLYABLE_NZ_G = 1.8


def _check(refs, vehicle=None):
    for ref in refs:
        td = twin.fly(ref, vehicle=vehicle)
        if ref.touchdown.x_ft < 0.0:
            # ALIP itself plans this touchdown before the runway threshold: the twin, flying the
            # plan, rightly ends short of the runway (twin.Runway)
            assert td.status == "undershoot", (ref.iloads, td.status, td.reason)
            continue
        assert td.status == "ok", (ref.iloads, td.reason)
        if ref.nz_max_g <= FLYABLE_NZ_G and vehicle is None:
            assert 0.5 <= td.sink_rate_fps <= 6.5, ref.iloads
            assert abs(td.keas - ref.touchdown.v_keas) < 15.0, ref.iloads
            assert abs(td.downrange_ft - ref.touchdown.x_ft) < 1500.0, ref.iloads


def test_box_sample_lands():
    _check(_feasible_references(5, seed=2))


@pytest.mark.slow
def test_box_sample_lands_large():
    refs = _feasible_references(40, seed=3)
    _check(refs)
    _check(refs[:20], twin.Vehicle().perturbed(drag=1.11, lift=0.99, pitch_moment=1.13))
