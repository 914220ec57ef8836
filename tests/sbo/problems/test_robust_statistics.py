"""Robust design without the twin: statistics, failure as the worst case, the expanding evaluator
(common random numbers, per-member storage, exact resume), and bad ``[robust]`` input."""

from __future__ import annotations

import math

import numpy as np
import pytest

from sbo.config import ConfigError
from sbo.evaluators import SerialEvaluator, Task
from sbo.evaluators.expansion import ExpandingEvaluator, is_expanded, member_run_id
from sbo.landing.robust_config import RobustConfig
from sbo.landing.spec import LANDING_OUTPUTS, LANDING_TOLERANCES, landing_objective
from sbo.objective import Objective
from sbo.optimize import main
from sbo.problems.protocol import Outcome
from sbo.problems.robust import (
    aggregate,
    failure_loss_of,
    flight_losses,
    robust_objective,
    robust_output_names,
    statistic_of,
)
from sbo.store.keys import draw_key
from sbo.store.store import MEMORY, Store

# ------------------------------------------------------------------ statistics


LOSSES = np.arange(1.0, 11.0)  # 1 .. 10
NONE = np.zeros(10, dtype=bool)


def test_mean_and_mean_plus_k_sigma():
    assert statistic_of(LOSSES, NONE, "mean") == pytest.approx(5.5)
    sigma = math.sqrt(np.mean((LOSSES - 5.5) ** 2))  # population sigma
    assert statistic_of(LOSSES, NONE, "mean_std", k=2.0) == pytest.approx(5.5 + 2 * sigma)
    assert statistic_of(LOSSES, NONE, "mean_std", k=0.0) == pytest.approx(5.5)


def test_cvar_is_the_mean_of_the_worst_share():
    assert statistic_of(LOSSES, NONE, "cvar", beta=0.9) == pytest.approx(10.0)  # worst 10 %
    assert statistic_of(LOSSES, NONE, "cvar", beta=0.8) == pytest.approx(9.5)  # worst 2
    assert statistic_of(LOSSES, NONE, "cvar", beta=0.5) == pytest.approx(8.0)  # worst 5
    # fractional tail: beta 0.75 on 10 flights = the worst 2.5 flights
    assert statistic_of(LOSSES, NONE, "cvar", beta=0.75) == pytest.approx((10 + 9 + 0.5 * 8) / 2.5)
    # order of the flights does not matter; one flight: its own loss at every level
    assert statistic_of(LOSSES[::-1], NONE, "cvar", beta=0.8) == pytest.approx(9.5)
    for beta in (0.1, 0.5, 0.9, 0.99):
        assert statistic_of(np.array([3.25]), NONE[:1], "cvar", beta=beta) == pytest.approx(3.25)


def test_cvar_between_mean_and_max():
    rng = np.random.default_rng(0)
    losses = rng.gamma(2.0, 1.0, size=37)
    for beta in (0.05, 0.5, 0.9, 0.97):
        v = statistic_of(losses, np.zeros(37, bool), "cvar", beta=beta)
        assert losses.mean() - 1e-12 <= v <= losses.max() + 1e-12


def test_exceedance_probability():
    exceeded = np.array([True, False, False, True] + [False] * 6)
    assert statistic_of(LOSSES, exceeded, "exceedance") == pytest.approx(0.2)


def test_unknown_statistic_and_no_flights():
    with pytest.raises(ValueError, match="unknown robust statistic"):
        statistic_of(LOSSES, NONE, "median")
    with pytest.raises(ValueError, match="at least one flight"):
        statistic_of(np.array([]), np.array([], bool), "mean")


OBJ = landing_objective()
TOL = tuple(LANDING_TOLERANCES[n] for n in LANDING_OUTPUTS)
GOOD = Outcome((2.0, 195.0, 2500.0))  # on target: loss 0, inside the tolerances
OFF = Outcome((2.5, 195.0, 2500.0))  # sink 0.5 off: loss 2/3, outside the 0.25 tolerance
CRASH = Outcome((12.0, 200.0, 1500.0), status="crashed", reason="sink")


def test_failure_is_the_worst_case():
    assert failure_loss_of(np.array([]), 10.0) == 10.0
    assert failure_loss_of(np.array([0.5, 2.0]), 10.0) == 10.0
    assert failure_loss_of(np.array([0.5, 14.0]), 10.0) == 15.0  # above every landed flight
    losses, failed, exceeded = flight_losses([GOOD, OFF, CRASH], OBJ, TOL, 10.0)
    assert losses[:2] == pytest.approx([0.0, 2 / 3])
    assert losses[2] == 10.0 and losses[2] > losses[:2].max()
    assert failed.tolist() == [False, False, True]
    assert exceeded.tolist() == [False, True, True]  # a failure leaves the tolerances


def test_aggregate_scores_the_statistic_and_counts_failures():
    cfg = RobustConfig(n=4, statistic="mean")
    out = aggregate([GOOD, OFF, CRASH, GOOD], OBJ, TOL, cfg)
    assert out.ok and out.y == pytest.approx(((0 + 2 / 3 + 10 + 0) / 4,))
    assert "1 of 4 flights failed (crashed 1)" in out.reason
    cfg = RobustConfig(n=4, statistic="exceedance")
    assert aggregate([GOOD, OFF, CRASH, GOOD], OBJ, TOL, cfg).y == (0.5,)
    cfg = RobustConfig(n=4, statistic="cvar", beta=0.75)  # the worst flight: the crash
    assert aggregate([GOOD, OFF, CRASH, GOOD], OBJ, TOL, cfg).y == pytest.approx((10.0,))


def test_aggregate_all_failed_is_a_failed_query():
    div = Outcome.failure("diverged", "load factor")
    out = aggregate([CRASH, div, CRASH], OBJ, TOL, RobustConfig(n=3))
    assert out.status == "crashed" and out.y is None
    assert "all 3 flights failed (crashed 2, diverged 1)" in out.reason


def test_stats_target_adds_per_output_statistics_with_zero_weight():
    names = robust_output_names("stats", LANDING_OUTPUTS)
    assert names[0] == "robust_loss" and "sink_rate_fps_mean" in names and len(names) == 7
    out = aggregate([GOOD, OFF, CRASH], OBJ, TOL, RobustConfig(n=3, surrogate="stats"))
    assert len(out.y) == 7
    assert out.y[1:3] == pytest.approx((2.25, 0.25))  # sink mean, std over the landed flights
    obj = robust_objective(names)
    assert obj(np.asarray(out.y)) == pytest.approx(out.y[0])  # the loss is the robust loss
    assert robust_objective(("robust_loss",))(np.array([0.7])) == pytest.approx(0.7)


def test_one_flight_equals_its_own_loss_for_every_statistic():
    for statistic in ("mean", "mean_std", "cvar"):
        out = aggregate([OFF], OBJ, TOL, RobustConfig(n=1, statistic=statistic))
        assert out.y == pytest.approx((OBJ(np.asarray(OFF.y)),))


# ------------------------------------------------------------------ config


@pytest.mark.parametrize(
    ("table", "field"),
    [
        ({"n": 0}, "robust.n"),
        ({"n": -3}, "robust.n"),
        ({"statistic": "median"}, "robust.statistic"),
        ({"beta": 1.0}, "robust.beta"),
        ({"beta": 0.0}, "robust.beta"),
        ({"k": -1.0}, "robust.k"),
        ({"surrogate": "gp"}, "robust.surrogate"),
        ({"turbulence": "storm"}, "robust.turbulence"),
        ({"sigma": 1}, "robust.sigma"),
    ],
)
def test_bad_robust_config(table, field):
    with pytest.raises(ConfigError, match=field.replace(".", r"\.")):
        RobustConfig.from_mapping(table)


@pytest.mark.parametrize(
    ("toml", "flags", "field"),
    [
        ("[robust]\nn = 0\n", [], "robust.n"),
        ("", ["--robust", "0"], "robust.n"),
        ('[robust]\nstatistic = "median"\n', [], "robust.statistic"),
        ("[robust]\nbeta = 1.5\n", [], "robust.beta"),
        ("[robust]\nbeta = 0\n", ["--robust", "4"], "robust.beta"),
        ("[robust]\nbogus = 1\n", [], "robust.bogus"),
    ],
)
def test_bad_robust_input_exits_2_naming_the_field(tmp_path, capsys, toml, flags, field):
    cfg = tmp_path / "c.toml"
    cfg.write_text(toml)
    code = main(["--config", str(cfg), *flags, "--out", str(tmp_path / "o"), "--quiet"])
    err = capsys.readouterr().err.strip()
    assert code == 2
    assert len(err.splitlines()) == 1 and field in err, err


def test_robust_needs_the_landing_problem(tmp_path, capsys):
    assert main(["--problem", "quadratic", "--robust", "4", "--out", str(tmp_path)]) == 2
    assert "landing only" in capsys.readouterr().err


def test_flag_overrides_the_table():
    from sbo.landing.optimize_cli import parse

    assert parse([]).robust is None
    assert parse(["--robust", "8"]).robust == RobustConfig(n=8)
    assert parse([]).loop.n_initial == 400  # still air: unchanged
    assert parse(["--robust", "8"]).loop.n_initial == 100  # robust: each point costs N flights
    assert parse(["--robust", "8", "--initial", "30"]).loop.n_initial == 30


# ------------------------------------------------------------------ the expanding evaluator


class Member:
    """Member ``(x, j) -> y``: the same 'day' j for every x (common random numbers)."""

    input_names = ("x", "j")
    output_names = ("y",)
    bounds = np.array([[-1.0, 1.0], [0.0, 9.0]])

    def __init__(self):
        self.calls: list[tuple[float, ...]] = []

    def evaluate(self, x):
        self.calls.append(tuple(x))
        day = np.random.default_rng([7, int(x[1])]).normal()  # draw j of seed 7
        return Outcome((float(x[0]) + 0.1 * day,))


class Expanded:
    input_names = ("x",)
    output_names = ("robust_loss",)
    bounds = np.array([[-1.0, 1.0]])
    n_members = 5

    def __init__(self):
        self.member = Member()
        self.config = RobustConfig(n=5, statistic="mean")

    def member_problem(self):
        return self.member

    def member_inputs(self, x, j):
        return (*x, float(j))

    def aggregate(self, outcomes):
        return aggregate(outcomes, Objective(targets=(0.0,)), None, self.config)


def _tasks():
    return [
        Task("initial/000000", (0.2,)),
        Task("initial/000001", (-0.5,)),
        Task("iter/000000", (0.7,)),
    ]


def test_expansion_flies_the_same_draws_for_every_query_and_stores_each():
    problem = Expanded()
    assert is_expanded(problem)
    store = Store(MEMORY, run_id=member_run_id("default", problem))
    ev = ExpandingEvaluator(SerialEvaluator(), store)
    results = dict((t.key, out) for t, out in ev.run(problem, _tasks()))
    assert sorted(results) == sorted(t.key for t in _tasks())
    draws = {}
    for x, j in problem.member.calls:
        draws.setdefault(x, []).append(int(j))
    assert all(sorted(v) == list(range(5)) for v in draws.values())  # same N draws per query
    assert len(store) == 15 and draw_key("iter/000000", 4) in store
    rec = store.get(draw_key("iter/000000", 3))
    assert rec.source == "surrogate" and rec.iteration == 0 and rec.inputs == (0.7, 3.0)
    # differences between queries come from x only: y(x) - x is the same per draw
    noise = lambda key: [r.outputs[0] - r.inputs[0] for r in ev.members(key)]  # noqa: E731
    assert noise("initial/000000") == pytest.approx(noise("iter/000000"))
    expected = np.mean(np.abs([r.outputs[0] for r in ev.members("iter/000000")]))
    assert results["iter/000000"].y == pytest.approx((expected,))


def test_expansion_resume_repeats_none_and_loses_none(tmp_path):
    path = tmp_path / "s.sqlite"
    ref = dict(
        (t.key, out.y)
        for t, out in ExpandingEvaluator(SerialEvaluator(), Store(MEMORY)).run(Expanded(), _tasks())
    )
    # interrupted after 7 member flights (the second query half done)
    ev = ExpandingEvaluator(SerialEvaluator(), Store(path, run_id="m"))
    inner = ev.inner.run
    ev.inner.run = lambda p, tasks: (r for i, r in enumerate(inner(p, tasks)) if i < 7)
    got = dict((t.key, out.y) for t, out in ev.run(Expanded(), _tasks()))
    ev.close()
    assert list(got) == ["initial/000000"]
    problem = Expanded()
    ev = ExpandingEvaluator(SerialEvaluator(), Store(path, run_id="m"))
    got.update((t.key, out.y) for t, out in ev.run(problem, _tasks()))
    assert len(problem.member.calls) == 15 - 7 and ev.n_run == 8  # none repeated
    assert got == ref  # the same outcomes as uninterrupted
    assert len(ev.store) == 15
    # every member stored but the query not told yet: aggregated from the store, nothing flown
    problem = Expanded()
    ev2 = ExpandingEvaluator(SerialEvaluator(), Store(MEMORY))
    ev2._members = dict(ev._members)
    again = dict((t.key, out.y) for t, out in ev2.run(problem, _tasks()))
    assert again == ref and problem.member.calls == []
    ev.close()


def test_the_member_run_is_named_by_the_expanded_problem(tmp_path):
    from sbo.config import ConfigError
    from sbo.evaluators.expansion import open_member_store

    assert member_run_id("default", Expanded()) == "default/evaluations"  # names none
    named = Expanded()
    named.member_run_suffix = "days"
    assert member_run_id("run", named) == "run/days"
    path = tmp_path / "s.sqlite"
    with open_member_store(named, path, "run", {"a": 1}, resume=False, overwrite=False) as store:
        assert store.run_id == "run/days"
        ev = ExpandingEvaluator(SerialEvaluator(), store, own_store=False)
        list(ev.run(named, _tasks()[:1]))
    with pytest.raises(ConfigError, match="already holds 5 member days of run 'run'"):
        open_member_store(named, path, "run", {"a": 1}, resume=False, overwrite=False)


def test_plain_problems_pass_through():
    from sbo.landing.standin import get_problem

    p = get_problem("quadratic")
    ev = ExpandingEvaluator(SerialEvaluator(), Store(MEMORY))
    ((task, out),) = list(ev.run(p, [Task("nominal", p.bounds.mean(axis=1))]))
    assert out.ok and len(ev.store) == 0


# ------------------------------------------------------------------ one source of the levels


def test_the_turbulence_levels_are_the_twins():
    from sbo.landing.montecarlo.cli import build_parser as montecarlo_parser
    from twin.cli import _build_parser as twin_parser
    from twin.disturbances import TURBULENCE_LEVELS

    levels = ("none", "light", "moderate", "severe")
    assert tuple(TURBULENCE_LEVELS) == levels  # the order of every help text
    for parser in (montecarlo_parser(), twin_parser()):
        (action,) = [a for a in parser._actions if a.dest == "turbulence"]
        assert tuple(action.choices) == levels
    for level in levels:
        assert RobustConfig(turbulence=level).turbulence == level
    with pytest.raises(ConfigError, match="robust.turbulence must be one of none, light"):
        RobustConfig(turbulence="storm")
    with pytest.raises(ConfigError, match="robust.turbulence"):
        RobustConfig(turbulence={})  # an unhashable TOML value, refused by name


def test_robust_config_serialises_as_before():
    """``fingerprint_dict`` goes into store fingerprints: without requirements its bytes must
    not change (the chance and verification keys stay out)."""
    import json

    text = json.dumps(RobustConfig(n=3).fingerprint_dict(), sort_keys=False)
    assert text == (
        '{"n": 3, "seed": 0, "statistic": "cvar", "beta": 0.9, "k": 2.0, "failure_loss": 10.0, '
        '"surrogate": "loss", "turbulence": "moderate", "dispersions": {}}'
    )
    with pytest.raises(ConfigError, match=r"robust\.seed must be an integer in \[0, 2\*\*31\)"):
        RobustConfig(seed=2**31)
