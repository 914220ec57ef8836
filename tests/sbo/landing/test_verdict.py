"""The 3-sigma verdict: Clopper-Pearson bounds, flights to decide, bootstrap, rows, rendering."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
from scipy.stats import beta, binomtest

from sbo.landing.requirements import Requirement, Requirements
from sbo.landing.verdict import (
    bootstrap_ci,
    clopper_pearson,
    evaluate,
    flights_to_decide,
    margin_at_level,
    per_look_confidence,
)

ALLOWED_3SIGMA = 1.0 - 0.99865


@pytest.mark.parametrize(("k", "n"), [(0, 10), (0, 2218), (1, 100), (3, 100), (7, 500), (50, 60)])
def test_clopper_pearson_equals_scipy(k: int, n: int) -> None:
    lower, upper = clopper_pearson(k, n)
    assert upper == pytest.approx(binomtest(k, n, alternative="less").proportion_ci(0.95).high)
    assert lower == pytest.approx(binomtest(k, n, alternative="greater").proportion_ci(0.95).low)
    two = binomtest(k, n).proportion_ci(0.90, method="exact")
    assert (lower, upper) == pytest.approx((two.low, two.high))
    if k > 0:
        assert upper == pytest.approx(beta.ppf(0.95, k + 1, n - k))
        assert lower == pytest.approx(beta.ppf(0.05, k, n - k + 1))
    else:
        assert upper == pytest.approx(1 - 0.05 ** (1 / n)) and lower == 0.0


def test_zero_violations_need_2218_flights_for_3_sigma() -> None:
    assert clopper_pearson(0, 2218)[1] <= ALLOWED_3SIGMA < clopper_pearson(0, 2217)[1]
    assert flights_to_decide(0, 0, ALLOWED_3SIGMA) == 2218
    assert flights_to_decide(0, 1000, ALLOWED_3SIGMA) == 1218
    assert flights_to_decide(0, 2218, ALLOWED_3SIGMA) == 0


@pytest.mark.parametrize(("k", "n"), [(1, 1000), (2, 3000), (3, 1000), (4, 1500)])
def test_flights_to_decide_is_the_first_deciding_n_at_the_current_rate(k: int, n: int) -> None:
    more = flights_to_decide(k, n, ALLOWED_3SIGMA)
    assert more is not None and more > 0
    rate, total = k / n, n + more

    def decided(m: int) -> bool:
        lo, up = clopper_pearson(rate * m, m)
        return up <= ALLOWED_3SIGMA or lo > ALLOWED_3SIGMA

    assert decided(total) and not decided(total - 1)


def test_flights_to_decide_at_the_allowed_rate_is_none() -> None:
    assert flights_to_decide(27, 20_000, ALLOWED_3SIGMA) is None


def test_per_look_confidence_is_bonferroni() -> None:
    assert per_look_confidence(0.95, 5) == pytest.approx(0.99)
    assert per_look_confidence(0.95, 1) == 0.95


def test_margin_at_level_is_an_order_statistic_and_failures_are_minus_inf() -> None:
    m = np.arange(1000, dtype=float)
    assert margin_at_level(m, 0.99865) == 1.0  # ceil(1000 * 0.00135) = 2nd smallest
    assert margin_at_level(m, 0.99865) == np.quantile(m, 0.00135, method="inverted_cdf")
    m[:2] = np.nan
    assert margin_at_level(m, 0.99865) == -math.inf


def test_bootstrap_is_seeded_and_reproducible() -> None:
    m = np.random.default_rng(3).normal(5.0, 1.0, 800)
    a = bootstrap_ci(m, 0.95, seed=11, n_boot=400)
    assert a == bootstrap_ci(m, 0.95, seed=11, n_boot=400)
    assert a != bootstrap_ci(m, 0.95, seed=12, n_boot=400)
    assert a[0] <= margin_at_level(m, 0.95) <= a[1]
    # an ordinary bootstrap: the same as NumPy quantiles of resamples with the same generator
    rng = np.random.default_rng(11)
    idx = rng.integers(0, m.size, size=(400, m.size))
    stats = np.quantile(np.sort(m)[idx], 0.05, axis=1, method="inverted_cdf")  # (sorted first)
    assert a == tuple(np.quantile(stats, [0.025, 0.975], method="inverted_cdf"))


def _flights(n: int, seed: int = 0) -> list[dict]:
    rng = np.random.default_rng(seed)
    return [
        {
            "status": "ok",
            "sink_rate_fps": float(rng.normal(4.5, 1.0)),
            "weight_lb": 215_000.0,
            "horizontal_velocity_kt": 195.0,
            "downrange_ft": float(rng.normal(2_000.0, 300.0)),
            "crossrange_ft": float(rng.normal(0.0, 10.0)),
            "keas": float(rng.normal(190.5, 1.0)),
            "pitch_deg": 10.0,
            "nz_max_g": 1.8,
            "nz_flare_max_g": 1.6,
            "bounce_count": 0,
            "derotation_rate_dps": 1.5,
        }
        for _ in range(n)
    ]


#: A flight source that does not record the rollout (the verdict's "not evaluated" rows).
NO_ROLLOUT = set(_flights(1)[0]) - {"status"}


def test_verdict_demonstrates_violates_and_leaves_rollout_not_evaluated() -> None:
    flights = _flights(2300)
    v = evaluate(Requirements.default(), flights, n_boot=200, recorded=NO_ROLLOUT)
    by = {r.name: r for r in v.rows}
    names = ("tail_scrape", "tyre_speed", "no_bounce", "load_factor", "crossrange")
    for name in (*names, "derotation_rate"):
        assert by[name].status == "demonstrated" and by[name].k == 0, name
    for name in ("rollout", "brake_energy"):
        row = by[name]
        assert row.status == "not evaluated" and "not recorded" in row.note
        assert math.isnan(row.upper)
    assert v.not_evaluated == ("rollout", "brake_energy")
    assert v.status in ("demonstrated", "undecided")
    # one impossible requirement: the overall verdict is violated
    bad = Requirements.from_mapping({"tail_scrape": {"limit": 9.0}})
    v2 = evaluate(bad, flights, n_boot=50)
    assert {r.name: r for r in v2.rows}["tail_scrape"].status == "violated"
    assert v2.status == "violated"


def test_recorded_rollout_is_evaluated() -> None:
    flights = [{**f, "rollout_ft": 6_000.0, "brake_energy_ftlb": 30e6} for f in _flights(50)]
    v = evaluate(Requirements.default(), flights, n_boot=20)
    assert v.not_evaluated == ()
    row = {r.name: r for r in v.rows}["rollout"]
    assert row.status == "undecided" and row.more_flights == 2218 - 50


def test_failed_flights_violate_what_they_lack() -> None:
    flights = [*_flights(100), {"status": "crashed", "weight_lb": 230_000.0}]
    v = evaluate(Requirements.default(), flights, n_boot=20, recorded=NO_ROLLOUT)
    assert v.failed == 1 and v.n == 101
    for row in v.rows:
        if row.status != "not evaluated":
            assert row.k >= 1 and row.lacking == 1, row.name
            if row.level == 0.99865:  # (the smallest of 101 margins)
                assert row.margin == -math.inf
            assert row.upper == pytest.approx(clopper_pearson(row.k, 101)[1])


def test_landed_margin_leaves_the_failed_flights_out() -> None:
    """Failures above the allowed share make the margin at the level -inf; the landed margin is
    the same order statistic over the flights that landed."""
    landed = _flights(1000)
    flights = [*landed, *({"status": "crashed", "weight_lb": 215_000.0} for _ in range(5))]
    v = evaluate(Requirements.default(), flights, n_boot=20, recorded=NO_ROLLOUT)
    row = {r.name: r for r in v.rows}["tail_scrape"]
    assert row.margin == -math.inf and row.status == "violated"
    margins = np.sort([15.0 - f["pitch_deg"] for f in landed])
    assert row.margin_landed == margins[math.ceil(1000 * 0.00135) - 1] == 5.0
    sink = {r.name: r for r in v.rows}["sink_rate"]
    limit = 9.6 - 3.6 * (215_000.0 - 211_000.0) / 29_000.0  # the per-weight table at 215 klb
    expected = np.sort([limit - f["sink_rate_fps"] for f in landed])[1]  # ceil(1.35) - 1
    assert sink.margin_landed == pytest.approx(expected)
    assert row.to_dict()["margin_landed"] == 5.0
    assert "landed margin" in v.to_markdown()


def test_undecided_rows_say_how_many_more_flights() -> None:
    v = evaluate(Requirements.default(), _flights(300), n_boot=20, recorded=NO_ROLLOUT)
    row = {r.name: r for r in v.rows}["tail_scrape"]
    assert row.status == "undecided" and row.more_flights == 2218 - 300
    assert v.status == "undecided"


def test_not_evaluated_when_nothing_records_the_quantity_even_if_all_fail() -> None:
    reqs = Requirements((Requirement("r", "rollout_ft", "max", limit=1.0),))
    v = evaluate(reqs, [{"status": "crashed"}] * 10, n_boot=10, recorded=NO_ROLLOUT)
    assert v.rows[0].status == "not evaluated" and v.status == "undecided"


def test_to_dict_is_json_and_markdown_has_a_row_per_requirement() -> None:
    flights = [*_flights(40), {"status": "crashed"}]
    v = evaluate(Requirements.default(), flights, n_boot=20, seed=5, recorded=NO_ROLLOUT)
    d = v.to_dict()
    json.dumps(d, allow_nan=False)
    assert d["status"] == v.status and len(d["rows"]) == len(v.rows)
    assert d["rows"][0]["margin"] is None  # -inf: a failed flight
    md = v.to_markdown()
    for r in v.rows:
        assert f"| {r.name} |" in md
    assert "not evaluated: needs rollout_ft (not recorded)" in md
    assert f"Overall: **{v.status}**" in md
    assert v == evaluate(Requirements.default(), flights, n_boot=20, seed=5, recorded=NO_ROLLOUT)
