"""The TuRBO-style trust region (:mod:`sbo.search.trust_region`): grows on success, shrinks on failure,
restarts below the minimum, TuRBO's failure tolerance, and a state that is a pure function of the
told history."""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from sbo.config import ConfigError
from sbo.search.trust_region import (
    TrustRegionConfig,
    fail_tolerance,
    region,
    replay,
    start,
    update,
)

CFG = TrustRegionConfig()
TURBO = TrustRegionConfig(length_init=0.8)


def test_turbo_defaults_but_a_smaller_initial_length():
    assert (CFG.length_init, CFG.length_min, CFG.length_max) == (0.4, 0.5**7, 1.6)
    assert (CFG.success_tol, CFG.improvement) == (3, 1e-3)


@pytest.mark.parametrize(
    ("d", "q", "tol"), [(13, 1, 13), (13, 4, 4), (10, 4, 3), (2, 1, 4), (2, 8, 1)]
)
def test_fail_tolerance_is_ceil_max_4_over_q_d_over_q(d, q, tol):
    assert fail_tolerance(CFG, d, q) == tol
    assert fail_tolerance(TrustRegionConfig(fail_tol=7), d, q) == 7


def test_length_doubles_after_success_tol_successes_and_is_capped():
    s = start(TURBO, 10.0)
    losses = [9.0, 8.0, 7.0]  # each improves by more than 1e-3 relative
    for i, v in enumerate(losses):
        s = update(s, [v], TURBO, fail_tol=5)
        assert s.successes == (i + 1) % 3
    assert s.length == pytest.approx(1.6) and s.best == 7.0
    for v in (6.0, 5.0, 4.0):
        s = update(s, [v], TURBO, fail_tol=5)
    assert s.length == pytest.approx(1.6)  # capped at length_max


def test_length_halves_after_fail_tol_failures():
    s = start(TURBO, 1.0)
    for i in range(4):
        s = update(s, [1.0 - 1e-4], TURBO, fail_tol=4)  # below the relative margin: a failure
        assert s.length == (0.4 if i == 3 else 0.8)
    assert s.failures == 0 and s.best == pytest.approx(1.0 - 1e-4)


def test_a_success_resets_the_failure_count_and_vice_versa():
    s = start(TURBO, 1.0)
    s = update(s, [2.0], TURBO, fail_tol=3)
    s = update(s, [math.inf], TURBO, fail_tol=3)  # a failed evaluation is a failure
    assert (s.successes, s.failures) == (0, 2)
    s = update(s, [0.5], TURBO, fail_tol=3)
    assert (s.successes, s.failures, s.length) == (1, 0, 0.8)
    s = update(s, [0.5], TURBO, fail_tol=3)
    assert (s.successes, s.failures) == (0, 1)


def test_a_batch_succeeds_when_its_best_query_improves():
    s = update(start(CFG, 1.0), [5.0, math.inf, 0.9, 3.0], CFG, fail_tol=2)
    assert s.successes == 1 and s.best == 0.9


def test_restart_below_the_minimum_length():
    cfg = TrustRegionConfig(length_init=0.8, length_min=0.1)
    s = start(cfg, 1.0)
    lengths = []
    for _ in range(4):
        s = update(s, [2.0], cfg, fail_tol=1)
        lengths.append(s.length)
    # 0.8 -> 0.4 -> 0.2 -> 0.1 (not below the minimum) -> 0.05 < 0.1: restart at 0.8
    assert lengths == [0.4, 0.2, 0.1, 0.8] and s.restarts == 1
    assert (s.successes, s.failures, s.iterations) == (0, 0, 4)


def test_no_finite_best_yet_any_finite_loss_is_a_success():
    s = update(start(CFG, math.inf), [math.inf], CFG, fail_tol=2)
    assert s.failures == 1
    s = update(s, [3.0], CFG, fail_tol=2)
    assert s.successes == 1 and s.best == 3.0
    assert start(CFG, math.inf).to_dict()["best"] is None


batches = st.lists(
    st.lists(st.one_of(st.floats(0.0, 10.0), st.just(math.inf)), min_size=1, max_size=4),
    max_size=40,
)


@settings(max_examples=60, deadline=None)
@given(batches=batches, cut=st.integers(0, 40), d=st.integers(1, 20), q=st.integers(1, 4))
def test_replay_is_a_pure_function_of_the_history(batches, cut, d, q):
    """Replaying a prefix and then updating gives the replay of the whole history (resume)."""
    cut = min(cut, len(batches))
    tol = fail_tolerance(CFG, d, q)
    s = replay(CFG, d, q, 5.0, batches[:cut])
    for b in batches[cut:]:
        s = update(s, b, CFG, tol)
    full = replay(CFG, d, q, 5.0, batches)
    assert s == full == replay(CFG, d, q, 5.0, [list(b) for b in batches])
    assert CFG.length_min <= full.length <= CFG.length_max
    assert full.iterations == len(batches)


@settings(max_examples=60, deadline=None)
@given(
    center=st.lists(st.floats(0.0, 1.0), min_size=1, max_size=6),
    length=st.floats(1e-3, 2.0),
)
def test_region_is_the_cube_about_the_centre_within_the_unit_box(center, length):
    c = np.asarray(center)
    lo, hi = region(c, length)
    assert np.all(lo >= 0) and np.all(hi <= 1) and np.all(lo <= c) and np.all(c <= hi)
    assert np.all(hi - lo <= length + 1e-12)
    np.testing.assert_allclose(np.maximum(lo, c - length / 2), lo)
    lo, hi = region(c, length, enabled=False)
    assert np.all(lo == 0) and np.all(hi == 1)


@pytest.mark.parametrize(
    ("kw", "field"),
    [
        ({"length_min": 0.9}, "tr_length_min"),
        ({"length_max": 3.0}, "tr_length_max"),
        ({"success_tol": 0}, "tr_success_tol"),
        ({"fail_tol": -1}, "tr_fail_tol"),
        ({"improvement": 1.5}, "tr_improvement"),
    ],
)
def test_bad_constants_name_the_option(kw, field):
    with pytest.raises(ConfigError, match=field):
        TrustRegionConfig(**kw)
