"""TuRBO-1 and SCBO (``--method turbo|scbo``): the trust-region rules as pure functions with
numbers, the restart design, improvement on Branin, and the BoTorch baselines' acquisitions
(qLogNEI by default, qLogPoF before a first feasible point, ``acquisition = "qlogei"`` the old)."""

import json
import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from sbo.config import LoopConfig, StopConfig, TuningConfig
from sbo.methods import make_method
from sbo.methods.baselines import SCBO, BoTorchGP, TuRBO
from sbo.methods.baselines.feasibility_gp import signed_labels, violations
from sbo.methods.baselines.trust_region import (
    TURBO_REGION,
    LocalState,
    candidates,
    region,
    replay,
    resize,
    scbo_success,
    turbo_success,
)
from sbo.optimize import main
from sbo.problems.analytic import Branin
from sbo.store.keys import baseline_prefix

INF = math.inf
FAST = {"n_candidates": 512}


def config(n_initial=8, budget=12, seed=0):
    stop = StopConfig(tolerances=None, patience=0, repeat_tol=0.0)
    return LoopConfig(
        n_initial=n_initial,
        max_iterations=budget,
        seed=seed,
        stop=stop,
        tuning=TuningConfig(n_trials=0),
    )


# ------------------------------------------------------------------ success rules
def test_turbo_success_needs_a_relative_improvement_of_1e_3():
    assert turbo_success(1.0, 0.998)
    assert not turbo_success(1.0, 0.9995)  # better, but by less than 1e-3 * |best|
    assert not turbo_success(1.0, INF)  # a failure never succeeds
    assert turbo_success(INF, 5.0)  # the first finite loss of a region
    assert turbo_success(-2.0, -2.003) and not turbo_success(-2.0, -2.001)


def test_scbo_success_feasible_by_loss_infeasible_by_violation():
    assert scbo_success(1.0, 0.0, 0.99, 0.0)
    assert not scbo_success(1.0, 0.0, 0.9995, 0.0)
    assert scbo_success(INF, 1.0, 7.0, 0.0)  # first feasible point after a violating incumbent
    assert not scbo_success(1.0, 0.0, 0.5, 0.3)  # infeasible after a feasible incumbent
    assert scbo_success(INF, 2.0, INF, 1.0) and not scbo_success(INF, 1.0, INF, 1.0)


# ------------------------------------------------------------------ length and counts
def test_resize_expands_after_3_successes_and_caps_at_1_6():
    s = LocalState(length=0.8)
    for _ in range(2):
        s = resize(s, True, TURBO_REGION, 4)
    assert (s.length, s.successes) == (0.8, 2)
    s = resize(s, True, TURBO_REGION, 4)
    assert (s.length, s.successes, s.failures) == (1.6, 0, 0)
    for _ in range(3):
        s = resize(s, True, TURBO_REGION, 4)
    assert s.length == 1.6  # capped


def test_resize_shrinks_after_fail_tol_failures_and_a_success_resets_them():
    s = LocalState(length=0.8)
    for _ in range(3):
        s = resize(s, False, TURBO_REGION, 4)
    assert (s.length, s.failures) == (0.8, 3)
    s = resize(s, True, TURBO_REGION, 4)
    assert (s.successes, s.failures) == (1, 0)
    for _ in range(4):
        s = resize(s, False, TURBO_REGION, 4)
    assert (s.length, s.successes, s.failures) == (0.4, 0, 0)


def test_replay_counts_fail_tol_max_4_d_and_tracks_the_best():
    # d = 6: fail_tol = ceil(max(4, 6)) = 6; 5 failures keep the length, the 6th halves it
    init = [3.0, 2.0]
    s = replay([*init, 2.5, INF, 2.0, 9.0, 2.1], violations(np.array([*init, 2.5, INF, 2.0, 9, 2.1])),
               2, 6, restart_points=12)  # fmt: skip
    assert (s.length, s.failures, s.best, s.told) == (0.8, 5, 2.0, 5)
    losses = [*init, 2.5, INF, 2.0, 9.0, 2.1, 3.0]
    s = replay(losses, violations(np.array(losses)), 2, 6, restart_points=12)
    assert (s.length, s.failures) == (0.4, 0)
    losses = [*init, 1.0, 0.5, 0.2]  # three successes: doubled
    s = replay(losses, violations(np.array(losses)), 2, 6, restart_points=12)
    assert (s.length, s.successes, s.best) == (1.6, 0, 0.2)


def test_restart_below_length_min_then_a_sobol_design_then_a_fresh_region():
    # d = 2: fail_tol 4; 0.8 -> 0.4 -> ... -> 0.5**7 (0.0078125) after 6 halvings, < 0.5**7 at 7
    n_fail = 4 * 7
    losses = [1.0] + [2.0] * n_fail
    s = replay(losses, violations(np.array(losses)), 1, 2, restart_points=3)
    assert (s.restarts, s.design_left, s.start, s.length) == (1, 3, 1 + n_fail, 0.8)
    assert s.best == INF and s.best_violation == INF  # the new region has no data yet
    losses += [5.0, INF, 4.0]  # the restart design: the best of it is the new incumbent
    s = replay(losses, violations(np.array(losses)), 1, 2, restart_points=3)
    assert (s.design_left, s.best, s.best_violation, s.successes, s.failures) == (0, 4.0, 0, 0, 0)
    losses += [3.0]  # compared with the region's best (4.0), not the old 1.0
    s = replay(losses, violations(np.array(losses)), 1, 2, restart_points=3)
    assert (s.successes, s.best) == (1, 3.0)
    one_less = [1.0] + [2.0] * (n_fail - 1)
    s = replay(one_less, violations(np.array(one_less)), 1, 2, restart_points=3)
    assert (s.restarts, s.length, s.failures) == (0, 0.8 * 0.5**6, 3)


def test_scbo_replay_moves_to_the_first_feasible_point_and_then_by_loss():
    losses = [INF, INF, INF, 4.0, 4.001, 3.0]  # two initial failures
    s = replay(losses, violations(np.array(losses)), 2, 2, restart_points=4, constrained=True)
    # INF: violation 1 not below 1 (failure); 4.0 feasible after violating incumbent (success);
    # 4.001 not better (failure); 3.0 better (success)
    assert (s.best, s.best_violation, s.successes, s.failures) == (3.0, 0.0, 1, 0)


@settings(max_examples=40, deadline=None)
@given(st.lists(st.one_of(st.floats(0.01, 10.0), st.just(INF)), min_size=1, max_size=60))
def test_replay_is_a_pure_function_and_the_length_stays_in_range(losses):
    a = replay(losses, violations(np.array(losses)), 1, 3, restart_points=6)
    b = replay(list(losses), violations(np.array(losses)), 1, 3, restart_points=6)
    assert a == b
    assert TURBO_REGION.length_min <= a.length <= TURBO_REGION.length_max
    assert 0 <= a.design_left <= 6 and a.told == len(losses) - 1


# ------------------------------------------------------------------ region and candidates
def test_region_scales_sides_by_lengthscales_over_their_geometric_mean():
    lo, hi = region(np.array([0.5, 0.5]), 0.8, np.array([1.0, 4.0]))
    # weights (1, 4) / 2.5 -> normalised to geometric mean 1: (0.5, 2.0); sides 0.4 and 1.6
    np.testing.assert_allclose(hi - lo, [0.4, 1.0])  # 1.6 clipped to the unit cube
    np.testing.assert_allclose(lo, [0.3, 0.0])
    lo, hi = region(np.array([0.9, 0.1]), 0.4)
    np.testing.assert_allclose(lo, [0.7, 0.0]) and np.testing.assert_allclose(hi, [1.0, 0.3])


def test_candidates_perturb_about_20_over_d_dimensions_and_stay_in_the_region():
    d, c = 40, np.full(40, 0.5)
    lo, hi = np.full(d, 0.3), np.full(d, 0.7)
    X = candidates(c, lo, hi, 2000, seed=3)
    changed = X != c
    assert np.all(changed.sum(axis=1) >= 1)
    assert abs(changed.mean() - 20 / d) < 0.02  # probability min(20 / d, 1) per dimension
    assert np.all((X >= lo) & (X <= hi))
    np.testing.assert_array_equal(X, candidates(c, lo, hi, 2000, seed=3))  # seeded
    X2 = candidates(np.full(2, 0.5), np.zeros(2), np.ones(2), 100, seed=0)
    assert np.all(X2 != 0.5)  # d <= 20: every dimension perturbed


def test_signed_labels_and_violations():
    np.testing.assert_array_equal(signed_labels([True, False]), [-1.0, 1.0])
    np.testing.assert_array_equal(violations(np.array([0.3, INF])), [0.0, 1.0])


# ------------------------------------------------------------------ the baselines
def test_turbo_asks_the_restart_design_after_a_restart():
    b = TuRBO(2, 7, n_candidates=64, restart_points=3, length_min=0.3)  # 0.8 -> 0.4 -> 0.2: restart
    b.start(np.array([[0.5, 0.5], [0.1, 0.9]]), [1.0, 2.0])
    for _ in range(8):
        b.tell(b.ask(), 5.0)  # never better
    st_ = b.state()
    assert (st_.restarts, st_.design_left, st_.start) == (1, 3, 10)
    design = []
    for _ in range(3):
        design.append(b.ask())
        b.tell(design[-1], 4.0)
    again = TuRBO(2, 7, n_candidates=64, restart_points=3, length_min=0.3)._restart_point
    assert all(0 <= v <= 1 for u in design for v in u)
    assert len({tuple(u) for u in design}) == 3
    assert b.state().design_left == 0 and b.state().best == 4.0
    np.testing.assert_array_equal(design[0], again(st_))  # seeded by (seed, restart)


@pytest.mark.parametrize("name", ["turbo", "scbo"])
def test_improves_on_the_initial_design_of_branin(name):
    """Fixed seed, 8 initial points + 12 queries: the best loss falls well below the initial."""
    res = make_method(name, Branin(), config=config(8, 12), options=FAST).run()
    init = res.extra["initial_best_loss"]
    assert res.best.loss < 0.25 * init, (res.best.loss, init)
    assert res.best.key.startswith(baseline_prefix(name))


def test_turbo_and_scbo_settings_name_the_region():
    t, s = TuRBO(13, 0).settings(), SCBO(13, 0).settings()
    assert (t["n_candidates"], t["restart_points"], t["fail_tol"]) == (2600, 26, 13)
    assert (t["length_init"], t["length_min"], t["length_max"], t["success_tol"]) == (
        0.8, 0.5**7, 1.6, 3,
    )  # fmt: skip
    assert t["p_min"] == 0.5 and "p_min" not in s
    assert TuRBO(2, 0).settings()["n_candidates"] == 2000


@pytest.mark.parametrize(
    "cls, kw, match",
    [
        (TuRBO, {"p_min": 1.0}, "p_min"),
        (TuRBO, {"n_candidates": 0}, "n_candidates"),
        (TuRBO, {"restart_points": 0}, "restart_points"),
        (TuRBO, {"outcome": "exp"}, "outcome"),
        (TuRBO, {"length_min": 1.0}, "tr_length_min"),
        (SCBO, {"p_min": 0.5}, "p_min"),
        (BoTorchGP, {"acquisition": "ei"}, "acquisition"),
        (BoTorchGP, {"mc_samples": 0}, "mc_samples"),
    ],
)
def test_bad_options_are_refused(cls, kw, match):
    with pytest.raises(ValueError, match=match):
        cls(2, 0, **kw)


def test_bad_method_option_exits_2(tmp_path, capsys):
    cfg = tmp_path / "c.toml"
    cfg.write_text('[method]\nacquisition = "ei"\n')
    argv = ["--problem", "quadratic", "--method", "botorch", "--config", str(cfg)]
    assert main([*argv, "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "acquisition" in err[0] and "qlognei|qlogei" in err[0]


# ------------------------------------------------------------------ BoTorch acquisitions
def _gp(**kw):
    b = BoTorchGP(2, 0, num_restarts=2, raw_samples=32, maxiter=20, **kw)
    rng = np.random.default_rng(0)
    U = rng.random((6, 2))
    b.start(U, ((U - 0.3) ** 2).sum(axis=1) + 0.01)
    return b


def test_the_default_acquisition_is_qlognei_and_qlogei_the_old_logei():
    from botorch.acquisition import LogExpectedImprovement, qLogNoisyExpectedImprovement

    new, old = _gp(), _gp(acquisition="qlogei")
    U, loss = new.training_data()
    assert isinstance(new._acquisition(U, loss, 1), qLogNoisyExpectedImprovement)
    assert isinstance(old._acquisition(U, loss, 1), LogExpectedImprovement)
    assert new.settings()["acquisition"] == "qlognei"
    u_new, u_old = new.ask(), old.ask()
    assert np.all((u_new >= 0) & (u_new <= 1)) and not np.allclose(u_new, u_old)


@pytest.mark.parametrize("name", ["botorch", "botorch-constrained"])
def test_qlogpof_moves_away_from_failures_until_a_point_is_feasible(name):
    """Every told point failed (corner u < 0.3): the proposal maximises qLogPoF of the
    feasibility GP, far from the failures; with acquisition = "qlogei" (``--method botorch``'s
    default: the old baseline) there is no such phase."""
    from sbo.methods import make_baseline_for
    from sbo.objective import Objective

    obj = Objective((0.0,))
    opts = {"num_restarts": 2, "raw_samples": 64, "maxiter": 30}
    b = make_baseline_for(name, 2, config(), obj, {**opts, "acquisition": "qlognei"})
    U = np.random.default_rng(1).random((6, 2)) * 0.3
    b.start(U, [INF] * 6)
    assert b._searching_feasibility()
    u = b.ask()
    assert np.min(np.linalg.norm(U - u, axis=1)) > 0.3, u
    old = make_baseline_for(name, 2, config(), obj, {**opts, "acquisition": "qlogei"})
    old.start(U, [INF] * 6)
    assert not old._searching_feasibility()
    b.tell(u, 1.0)
    assert not b._searching_feasibility()  # a feasible point: qLogNEI from now on


def test_botorch_results_json_names_the_acquisition(tmp_path):
    cfg = tmp_path / "c.toml"
    cfg.write_text("[method]\nnum_restarts = 2\nraw_samples = 32\nmaxiter = 20\n")
    out = tmp_path / "o"
    argv = ["--problem", "quadratic", "--method", "botorch-constrained", "--initial", "6"]
    argv += ["--iterations", "2", "--quiet", "--config", str(cfg), "--out", str(out)]
    assert main(argv) == 0
    s = json.loads((out / "results.json").read_text())["method"]["settings"]
    assert s["acquisition"] == "qlognei" and s["mc_samples"] == 128
    assert s["acquisition_function"].startswith("qLogNEI x p(ok|x)")
