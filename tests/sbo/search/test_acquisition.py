"""Acquisitions through an ensemble (:mod:`sbo.search.acquisition`): LCB (kappa = 0 is the members' mean
objective), EI, Thompson; the projected multi-start search; the greedy separated batch."""

import numpy as np
import pytest
import torch
from hypothesis import given, settings
from hypothesis import strategies as st

from sbo.landing.standin import LandingLike
from sbo.models.ensemble import Ensemble, EnsembleConfig
from sbo.search.acquisition import (
    Acquisition,
    expected_improvement,
    lcb,
    member_losses,
    minimise,
    select_batch,
)
from sbo.search.input_search import sobol

LOSSES = torch.tensor([[1.0, 4.0], [3.0, 0.0], [2.0, 2.0]], dtype=torch.float64)  # K=3, S=2


@pytest.fixture(scope="module")
def fitted():
    p = LandingLike()
    X = sobol(40, p.bounds, 1)
    Y = np.array([p.f(x) for x in X])
    ens = Ensemble(EnsembleConfig(members=4, width=16, epochs=60), p.bounds).fit(X, Y, seed=0)
    return p, ens, sobol(16, p.bounds, 2)


def test_lcb_with_kappa_0_equals_the_mean_objective_of_the_members(fitted):
    p, ens, X = fitted
    obj = p.default_objective()
    members = ens.predict_members(X)  # (K, N, n)
    expected = np.mean([obj(m) for m in members], axis=0)  # NumPy objective per member
    with torch.no_grad():
        got = lcb(member_losses(ens, obj, torch.from_numpy(X)), kappa=0.0).numpy()
    np.testing.assert_allclose(got, expected, rtol=1e-12)
    assert Acquisition("lcb", 0.0)(member_losses(ens, obj, torch.from_numpy(X))).shape == (16,)


def test_lcb_is_mean_minus_kappa_times_the_population_std():
    # column 0: losses 1, 3, 2 -> mean 2, std sqrt(2/3); column 1: 4, 0, 2 -> mean 2, std sqrt(8/3)
    got = lcb(LOSSES, kappa=1.5).numpy()
    np.testing.assert_allclose(got, [2 - 1.5 * np.sqrt(2 / 3), 2 - 1.5 * np.sqrt(8 / 3)])


def test_expected_improvement_under_the_ensemble():
    # best 2.5: column 0 improvements 1.5, 0, 0.5 -> 2/3; column 1: 0, 2.5, 0.5 -> 1
    np.testing.assert_allclose(expected_improvement(LOSSES, 2.5).numpy(), [2 / 3, 1.0])
    np.testing.assert_allclose(Acquisition("ei")(LOSSES, best=2.5).numpy(), [-2 / 3, -1.0])


def test_thompson_takes_each_starts_own_member():
    member = torch.tensor([2, 1])
    np.testing.assert_array_equal(Acquisition("thompson")(LOSSES, member=member).numpy(), [2, 0])
    with pytest.raises(ValueError, match="member"):
        Acquisition("thompson")(LOSSES)


def test_bad_acquisition():
    with pytest.raises(ValueError, match="acquisition"):
        Acquisition("ucb")
    with pytest.raises(ValueError, match="kappa"):
        Acquisition("lcb", -1.0)


def test_lcb_gradient_is_finite_where_the_members_agree():
    u = torch.zeros(3, dtype=torch.float64, requires_grad=True)
    same = torch.stack([u.sum()[None] * 0 + 1.0] * 4)  # (K=4, S=1), spread 0
    lcb(same, 2.0).sum().backward()
    assert torch.isfinite(u.grad).all()


@settings(max_examples=30, deadline=None)
@given(
    target=st.lists(st.floats(-0.5, 1.5), min_size=2, max_size=2),
    lo=st.floats(0.0, 0.4),
    size=st.floats(0.1, 0.6),
)
def test_minimise_finds_the_box_constrained_minimum_of_a_quadratic(target, lo, size):
    """min |u - target|^2 over [lo, lo + size]^2 is target clipped to the box; every start's
    result stays inside the box."""
    t = torch.tensor(target, dtype=torch.float64)
    lo_v, hi_v = np.full(2, lo), np.full(2, lo + size)
    starts = lo_v + size * sobol(8, np.array([[0.0, 1.0]] * 2), 0)
    u, v = minimise(lambda x: ((x - t) ** 2).sum(-1), starts, lo_v, hi_v, 300, 0.05)
    assert np.all(u >= lo_v) and np.all(u <= hi_v)
    best = np.clip(np.asarray(target), lo_v, hi_v)
    np.testing.assert_allclose(u[np.argmin(v)], best, atol=5e-3)
    np.testing.assert_allclose(v, ((u - np.asarray(target)) ** 2).sum(-1), rtol=1e-9)


def test_select_batch_is_greedy_distinct_and_separated():
    cands = np.array([[0.50, 0.5], [0.51, 0.5], [0.9, 0.9], [0.1, 0.1], [0.52, 0.52]])
    vals = np.array([0.0, 0.1, 0.5, 0.3, 0.2])
    # 1 and 4 are within 0.05 of 0: skipped; then 3 (0.3) and 2 (0.5)
    assert select_batch(cands, vals, 3, np.empty((0, 2)), 0.05) == [0, 3, 2]
    # an evaluated point next to candidate 0 rules it (and its neighbours) out
    assert select_batch(cands, vals, 2, np.array([[0.5, 0.49]]), 0.05) == [3, 2]
    # too few admissible: fewer than q
    assert select_batch(cands, vals, 5, np.empty((0, 2)), 0.05) == [0, 3, 2]
    assert select_batch(cands, vals, 5, np.empty((0, 2)), 0.0) == [0, 1, 4, 3, 2]


def test_select_batch_groups_give_each_slot_its_own_candidates():
    cands = np.array([[0.1, 0.1], [0.5, 0.5], [0.9, 0.9], [0.3, 0.7]])
    vals = np.array([0.0, 1.0, 2.0, 3.0])
    groups = [np.array([False, True, False, True]), np.array([False, False, True, True])]
    assert select_batch(cands, vals, 2, np.empty((0, 2)), 0.01, groups) == [1, 2]
