"""Chance-constraint estimators against a brute-force Monte Carlo of an analytic problem.

The cheap problem: a member's output is y = mu(x) + s(x) e, e standard normal, and the
requirement is y <= L at 99.865 %; the margin is L - y and the true P(violate) is
Phi((mu - L) / s) in closed form.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st
from scipy.stats import norm

from sbo.problems.chance import (
    Z_CLIP,
    beta_estimate,
    estimate,
    normal_tail,
    normalised_margin,
    z_of,
)

LEVEL = 0.99865
L = 10.0


def mu_s(x: float) -> tuple[float, float]:
    """Input-dependent mean and standard deviation of the output."""
    return 4.0 + 2.0 * x, 1.0 + 0.5 * x


def true_p(x: float) -> float:
    mu, s = mu_s(x)
    return float(norm.sf((L - mu) / s))


def margins(x: float, rng: np.random.Generator, shape) -> np.ndarray:
    mu, s = mu_s(x)
    return L - (mu + s * rng.standard_normal(shape))


def test_the_brute_force_monte_carlo_agrees_with_the_closed_form():
    rng = np.random.default_rng(0)
    for x in (0.5, 1.0, 1.5):
        m = margins(x, rng, 100_000)
        bf = float(np.mean(m < 0))
        p = true_p(x)
        se = math.sqrt(p * (1 - p) / m.size)
        assert abs(bf - p) < 4 * se + 1e-5


def test_z_and_normalised_margin():
    assert z_of(LEVEL) == pytest.approx(3.0, abs=1e-3)
    assert normalised_margin(1 - LEVEL, LEVEL) == pytest.approx(0.0, abs=1e-9)
    assert normalised_margin(0.0, LEVEL) == Z_CLIP
    assert normalised_margin(1.0, LEVEL) == -Z_CLIP
    assert normalised_margin(0.0228, LEVEL) == pytest.approx(-1.0, abs=0.01)


@pytest.mark.parametrize("x, n", [(0.7, 16), (1.0, 16), (1.0, 64), (0.8, 64)])
def test_normal_tail_is_unbiased_in_z_and_calls_feasibility_right(x, n):
    """Over 1000 replications of N members: the median normalised margin is within 0.15 (N = 16;
    the sample sigma runs low) / 0.1 (N = 64) of the truth (brute force), and the constraint is
    called right in most replications."""
    rng = np.random.default_rng(1)
    truth = normalised_margin(float(np.mean(margins(x, rng, 400_000) < 0)), LEVEL)
    assert truth == pytest.approx(normalised_margin(true_p(x), LEVEL), abs=0.05)
    reps = margins(x, rng, (1000, n))
    g = np.array([normal_tail([row], LEVEL).margin for row in reps])
    assert np.median(g) == pytest.approx(truth, abs=0.15 if n == 16 else 0.1)
    rmse = math.sqrt(float(np.mean((g - truth) ** 2)))
    assert rmse < (0.9 if n == 16 else 0.45)
    if abs(truth) > 0.5:  # clear cases: called right in >= 80 % (N = 16) / 95 % (N = 64)
        right = np.mean((g >= 0) == (truth >= 0))
        assert right >= (0.8 if n == 16 else 0.95)


def test_beta_estimate_covers_and_cannot_demonstrate_3_sigma_with_16_members():
    rng = np.random.default_rng(2)
    x = 1.5  # P about 0.2 %
    p = true_p(x)
    reps = margins(x, rng, (2000, 200))
    est = [beta_estimate([row], LEVEL) for row in reps]
    coverage = np.mean([e.p_upper >= p for e in est])
    assert coverage >= 0.93
    assert np.mean([e.p_violate for e in est]) == pytest.approx(p, rel=0.3)
    clean = beta_estimate([np.ones(16)], LEVEL)
    assert clean.p_violate == pytest.approx(0.5 / 17) and clean.margin < 0


def test_failed_members_count_apart_and_bound_the_probability_from_below():
    m = np.full(16, 5.0) + np.linspace(-0.1, 0.1, 16)
    m[3] = np.nan
    e = normal_tail([m], LEVEL)
    assert e.k_failed == 1 and e.k_violated == 1
    assert e.p_violate >= 1 / 16
    assert e.margin < 0
    all_failed = normal_tail([np.full(4, np.nan)], LEVEL)
    assert all_failed.p_violate == 1.0 and all_failed.margin == -Z_CLIP


def test_window_sides_add_and_count_constraints_use_the_share():
    rng = np.random.default_rng(3)
    y = rng.standard_normal(100_000)
    lo, hi = y + 3.2, 3.2 - y  # a symmetric window at +-3.2 sigma
    e = normal_tail([lo[:5000], hi[:5000]], LEVEL)
    assert e.p_violate == pytest.approx(2 * norm.sf(3.2), rel=0.5)
    bounce = np.zeros(16)
    bounce[2] = -1.0
    assert normal_tail([bounce], LEVEL, count=True).p_violate == pytest.approx(1 / 16)
    assert normal_tail([np.zeros(16)], LEVEL, count=True).margin == Z_CLIP


def test_unit_margin_is_mean_minus_z_std():
    m = np.array([1.0, 2.0, 3.0, 4.0])
    e = normal_tail([m], LEVEL)
    assert e.unit_margin == pytest.approx(m.mean() - z_of(LEVEL) * m.std(ddof=1))


@given(st.sampled_from(["gauss", "other"]))
def test_unknown_estimator_is_refused(name):
    with pytest.raises(ValueError, match="unknown chance estimator"):
        estimate(name, [np.ones(3)], LEVEL)
