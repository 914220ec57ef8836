"""Chance constraints of a robust landing query: the members record what the requirements read,
the query carries one normalised margin per requirement, failed members count apart."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from sbo.config import ConfigError
from sbo.landing.dispersed import record_outputs
from sbo.landing.robust import build_robust_landing_problem
from sbo.landing.robust_chance import sides
from sbo.landing.robust_config import RobustConfig
from sbo.problems.chance import Z_CLIP, normal_tail, normalised_margin
from sbo.problems.protocol import Outcome

pytest.importorskip("twin")

NAMES = record_outputs()


@pytest.fixture(scope="module")
def problem():
    return build_robust_landing_problem("", RobustConfig(n=4, requirements="default"))


def _flight(**over):
    """A clean landing: every requirement of the defaults met with room."""
    v = dict(
        sink_rate_fps=3.0, horizontal_velocity_kt=190.0, downrange_ft=2500.0, keas=195.0,
        crossrange_ft=0.0, nz_max_g=1.5, pitch_deg=10.0, nz_flare_max_g=1.3, bounce_count=0.0,
        bounce_height_ft=0.0, derotation_rate_dps=2.0, nose_gear_keas=150.0, rollout_ft=8000.0,
        stop_x_ft=11000.0, brake_energy_ftlb=1e7, weight_lb=215000.0,
    )  # fmt: skip
    v.update(over)
    return Outcome(tuple(v[n] for n in NAMES))


def test_outputs_are_the_loss_then_one_margin_per_recorded_requirement(problem):
    assert NAMES[:3] == ("sink_rate_fps", "horizontal_velocity_kt", "downrange_ft")
    assert len(NAMES) == 16 and NAMES[-1] == "weight_lb"
    assert problem.output_names[0] == "robust_loss"
    assert problem.constraint_outputs == problem.output_names[1:]
    assert "cc_sink_rate" in problem.constraint_outputs
    assert "cc_no_bounce" in problem.constraint_outputs
    assert problem.member_problem().output_names == NAMES
    assert problem.default_objective().weights[1:] == (0.0,) * len(problem.constraint_outputs)


def test_the_margins_follow_the_members(problem):
    rng = np.random.default_rng(0)
    flights = [_flight(sink_rate_fps=3.0 + 0.5 * rng.standard_normal()) for _ in range(4)]
    out = problem.aggregate(flights)
    assert out.ok and len(out.y) == len(problem.output_names)
    cc = dict(zip(problem.output_names, out.y, strict=True))
    sink = np.array([f.y[0] for f in flights])
    limit = problem.chance.requirements["sink_rate"].limit_at(215000.0)
    expect = normal_tail([limit - sink], 0.99865).margin
    assert cc["cc_sink_rate"] == pytest.approx(expect)
    assert cc["cc_no_bounce"] == Z_CLIP  # no bounce in 4 members: counted, not a normal tail
    assert out.y[0] == problem.aggregate(flights).y[0]


def test_a_failed_member_counts_as_a_violation_of_every_requirement(problem):
    flights = [_flight() for _ in range(3)] + [Outcome.failure("crashed", "test")]
    cc = problem.aggregate(flights).y[1:]
    # identical clean landings (sigma 0) and one failure: P(violate) = 1/4 for every requirement
    for r, g in zip(problem.chance.evaluated, cc, strict=True):
        assert g == pytest.approx(normalised_margin(0.25, r.level))
        assert g < 0


def test_window_requirements_have_two_sides(problem):
    r = problem.chance.requirements["touchdown_speed"]
    flights = [{"keas": 190.0, "status": "ok"}, {"status": "crashed"}]
    lo, hi = sides(r, flights)
    assert lo[0] == pytest.approx(190.0 - r.lower) and hi[0] == pytest.approx(r.upper - 190.0)
    assert math.isnan(lo[1]) and math.isnan(hi[1])


def test_real_member_flights_record_what_the_requirements_read(problem):
    out = problem.evaluate(np.asarray(problem.nominal))
    assert out.ok and len(out.y) == len(problem.output_names)
    assert all(math.isfinite(v) and abs(v) <= Z_CLIP for v in out.y[1:])


def test_chance_keys_need_requirements_and_stay_out_of_old_fingerprints():
    with pytest.raises(ConfigError, match="robust.verify_cap applies only with"):
        RobustConfig(verify_cap=5000)
    with pytest.raises(ConfigError, match="robust.verify_min_flights must be an integer >= 1"):
        RobustConfig(requirements="default", verify_min_flights=0)
    with pytest.raises(ConfigError, match="must be <= verify_cap"):
        RobustConfig(requirements="default", verify_min_flights=500, verify_cap=100)
    with pytest.raises(ConfigError, match="robust.estimator must be one of normal, beta"):
        RobustConfig(requirements="default", estimator="gumbel")
    plain = RobustConfig().fingerprint_dict()
    assert "requirements" not in plain and "verify_cap" not in plain
    assert RobustConfig(requirements="default").fingerprint_dict()["requirements"] == "default"


@pytest.mark.parametrize(
    "flags, message",
    [
        (["--requirements", "default"], "--requirements: applies only with --robust N"),
        (["--verify-cap", "100"], "--verify-cap: applies only with --robust N"),
        (["--robust", "4", "--verify-cap", "5000"], "robust.verify_cap applies only with"),
        (
            ["--robust", "4", "--requirements", "default", "--verify-min-flights", "0"],
            "robust.verify_min_flights must be an integer >= 1, got 0",
        ),
        (
            [
                "--robust",
                "4",
                "--requirements",
                "default",
                "--verify-min-flights",
                "500",
                "--verify-cap",
                "100",
            ],
            "robust.verify_min_flights must be <= verify_cap (100)",
        ),  # fmt: skip
        (
            ["--robust", "4", "--requirements", "default", "--estimator", "t"],
            "robust.estimator must be one of normal, beta",
        ),
        (
            ["--robust", "4", "--requirements", "/nonexistent.toml"],
            "requirements file /nonexistent.toml",
        ),
        (["--robust", "4", "--requirements", "default", "--verify-candidates", "x"], "integer"),
        (["--estimator", "beta"], "--estimator: applies only with --robust N"),
        (["--verify-candidates", "2"], "--verify-candidates: applies only with --robust N"),
        (["--verify-min-flights", "9"], "--verify-min-flights: applies only with --robust N"),
        (
            ["--robust", "4", "--estimator", "beta"],
            "robust.estimator applies only with robust.requirements (--requirements)",
        ),
        (
            ["--robust", "4", "--requirements", "default", "--verify-candidates", "0"],
            "robust.verify_candidates must be an integer >= 1, got 0",
        ),
        (
            ["--robust", "4", "--requirements", "default", "--verify-cap", "-3"],
            "robust.verify_cap must be an integer >= 1, got -3",
        ),
    ],
)
def test_bad_chance_input_is_one_line_and_exit_2(tmp_path, capsys, flags, message):
    from sbo.optimize import main

    try:
        code = main([*flags, "--out", str(tmp_path / "out"), "--quiet"])
    except SystemExit as exc:  # argparse: a flag that is not an integer
        code = exc.code
    assert code == 2
    err = capsys.readouterr().err.strip()
    assert message in err and len(err.splitlines()) == 1, err
    assert not (tmp_path / "out" / "store.sqlite").exists()


@pytest.mark.parametrize(
    "table, message",
    [
        ("verify_confidence = 1.5", "robust.verify_confidence must be in (0, 1), got 1.5"),
        ("verify_batch = 0", "robust.verify_batch must be an integer >= 1, got 0"),
        ("requirements = 3", "robust.requirements must be 'default' or a requirements TOML"),
        ('requirements = "BAD"', "sink_rate"),
    ],
)
def test_bad_chance_config_is_one_line_and_exit_2(tmp_path, capsys, table, message):
    from sbo.optimize import main

    bad = tmp_path / "bad.toml"
    bad.write_text("[requirements.sink_rate]\nlevel = 2.0\n")
    cfg = tmp_path / "run.toml"
    cfg.write_text("[robust]\nn = 4\n" + table.replace("BAD", str(bad)) + "\n")
    code = main(["--config", str(cfg), "--out", str(tmp_path / "out"), "--quiet"])
    assert code == 2
    err = capsys.readouterr().err.strip()
    assert message in err and len(err.splitlines()) == 1, err
    assert not (tmp_path / "out" / "store.sqlite").exists()


@settings(max_examples=25, deadline=None)
@given(
    key=st.sampled_from(["verify_candidates", "verify_min_flights", "verify_cap", "verify_batch"]),
    v=st.integers(max_value=0),
)
def test_verify_counts_below_one_are_refused_by_name(key, v):
    with pytest.raises(ConfigError, match=rf"robust\.{key} must be an integer >= 1, got {v}"):
        RobustConfig(requirements="default", **{key: v})


@settings(max_examples=25, deadline=None)
@given(lo=st.integers(1, 20_000), extra=st.integers(0, 20_000))
def test_verify_looks_within_the_cap_are_taken(lo, extra):
    cfg = RobustConfig(requirements="default", verify_min_flights=lo, verify_cap=lo + extra)
    assert (cfg.verify_min_flights, cfg.verify_cap) == (lo, lo + extra)
