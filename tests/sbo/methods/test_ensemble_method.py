"""``--method ensemble``: batch candidates distinct and in bounds, the right number of stored
evaluations for batch and serial runs, its own keys next to the shared initial data, the CLI
(``--batch``), a failing region it stops proposing in, and an in-process resume with a batch
half told that equals the uninterrupted run."""

import json

import numpy as np
import pytest

from sbo.config import LoopConfig, StopConfig, TuningConfig
from sbo.landing.standin import LandingLike
from sbo.methods import make_method
from sbo.methods.ensemble import EnsembleMethod, EnsembleOptions
from sbo.optimize import main
from sbo.problems.analytic import Quadratic
from sbo.problems.protocol import Outcome
from sbo.store.keys import (
    ensemble_key,
    ensemble_prefix,
    is_initial_data,
    iteration_of,
    kind_of,
    source_of,
)
from sbo.store.store import Store

#: small and fast settings (the defaults are measured in docs/ensemble.md)
FAST = {"members": 4, "width": 16, "epochs": 60, "starts": 16, "steps": 30}


class HalfPlane(Quadratic):
    """Quadratic with its optimum (0.3, -0.2) next to a failing half-plane x0 > 0.4."""

    name = "quadratic-halfplane"
    failure_statuses = ("crashed",)
    default_tolerances = None

    def evaluate(self, x):
        if x[0] > 0.4:
            return Outcome.failure("crashed", "failing half-plane x0 > 0.4")
        return super().evaluate(x)


def config(n_initial, iterations, seed=0):
    stop = StopConfig(tolerances=None, patience=0, repeat_tol=0.0)
    return LoopConfig(
        n_initial=n_initial,
        max_iterations=iterations,
        seed=seed,
        stop=stop,
        tuning=TuningConfig(n_trials=0),
    )


def ensemble(problem, cfg, batch=1, **kw):
    return make_method("ensemble", problem, config=cfg, options={**FAST, "batch": batch}, **kw)


def test_keys_of_the_ensemble():
    assert ensemble_key(4, 9) == "ensemble/q4/000009" and ensemble_prefix(1) == "ensemble/q1/"
    assert (
        kind_of("ensemble/q4/000009") == "ensemble"
        and source_of("ensemble/q4/000009") == "surrogate"
    )
    assert iteration_of("ensemble/q4/000009") == 2 and iteration_of("ensemble/q1/000009") == 9
    with pytest.raises(ValueError, match="batch"):
        ensemble_prefix(0)


@pytest.mark.parametrize(("batch", "iterations"), [(1, 5), (4, 3)])
def test_batch_and_serial_runs_store_the_right_number_of_evaluations(batch, iterations):
    p = LandingLike()
    method = ensemble(p, config(12, iterations), batch=batch)
    res = method.run()
    queries = [r for r in method.records if not is_initial_data(r.key)]
    assert res.n_evaluations == 1 + 12 + batch * iterations == len(method.records)
    assert res.iterations == iterations and res.stop_reason == "max_iterations"
    assert [r.key for r in queries] == [ensemble_key(batch, j) for j in range(batch * iterations)]
    assert [r.iteration for r in queries] == [j // batch for j in range(batch * iterations)]
    assert all(r.source == "surrogate" for r in queries)
    assert [h.key for h in res.history] == [r.key for r in queries]
    assert res.method["name"] == "ensemble" and res.method["settings"]["batch"] == batch
    assert res.extra["batch"] == batch and res.extra["trust_region"]["iterations"] == iterations


def test_batch_candidates_are_distinct_in_bounds_and_away_from_the_data():
    p = LandingLike()
    method = ensemble(p, config(12, 4), batch=6)
    method.run()  # 4 iterations told; propose the 5th batch from them
    X, stats = method.propose_batch(4)
    width = np.ptp(p.bounds, axis=1)
    U = (X - p.bounds[:, 0]) / width
    assert X.shape == (6, 13)
    assert np.all(X >= p.bounds[:, 0]) and np.all(X <= p.bounds[:, 1])
    sep = method.options.separation * stats[0]["tr_length"]
    gaps = [np.max(np.abs(U[i] - U[j])) for i in range(6) for j in range(i)]
    assert min(gaps) > sep
    E = (np.asarray([r.inputs for r in method.records]) - p.bounds[:, 0]) / width
    assert np.min(np.max(np.abs(E[:, None, :] - U[None]), axis=2)) > sep
    # inside the trust region about the best point
    best = (np.asarray(method.best_record().inputs) - p.bounds[:, 0]) / width
    assert np.all(np.abs(U - best) <= stats[0]["tr"]["length"] / 2 + 1e-12)
    again, _ = method.propose_batch(4)
    np.testing.assert_array_equal(X, again)  # deterministic


def test_ensemble_improves_on_an_analytic_problem():
    p = Quadratic()
    method = ensemble(p, config(6, 8), batch=2)
    res = method.run()
    assert res.best.key.startswith(ensemble_prefix(2))
    assert res.best.loss < 0.25 * res.extra["initial_best_loss"]


def test_it_stops_proposing_in_a_failing_region():
    """Injected failures (half-plane x0 > 0.4, 30 % of the box, 0.1 from the optimum): the
    failures are where injected, and after the first 8 queries at most 1 in 8 goes more than
    0.1 (5 % of the box) into the failing region."""
    p = HalfPlane()
    method = ensemble(p, config(10, 8), batch=2)
    res = method.run()
    queries = [r for r in method.records if not is_initial_data(r.key)]
    x0 = np.array([r.inputs[0] for r in queries])
    np.testing.assert_array_equal(~np.array([r.ok for r in queries]), x0 > 0.4)
    assert (x0[8:] > 0.5).mean() <= 0.125, x0.round(2).tolist()
    assert res.best.loss < 0.05
    assert 0 < res.extra["feasible_share"] <= 1


def test_shares_the_initial_data_with_other_methods(tmp_path):
    p = LandingLike()
    with Store(tmp_path / "s.sqlite", run_id="r") as store:
        for batch in (1, 3):
            ensemble(p, config(8, 2), batch=batch, store=store).run()
        make_method("sobol", p, config=config(8, 2), store=store).run()
        keys = [r.key for r in store.records()]
    assert len(keys) == 9 + 2 + 6 + 2
    assert sum(k.startswith(ensemble_prefix(1)) for k in keys) == 2
    assert sum(k.startswith(ensemble_prefix(3)) for k in keys) == 6


def test_resume_with_a_batch_half_told_equals_the_uninterrupted_run(tmp_path):
    p, cfg = LandingLike(), config(10, 3)
    ref = ensemble(p, cfg, batch=4)
    ref.run()
    with Store(tmp_path / "s.sqlite", run_id="r") as store:
        first = ensemble(p, cfg, batch=4, store=store)
        while first.iterations_done < 1 or first.ask_initial():  # initial data + batch 0
            for t in first.ask():
                first.tell(t, p.evaluate(np.asarray(t.x)))
        batch1 = first.ask()
        assert len(batch1) == 4
        for t in batch1[1:3]:  # 2 of 4 told, then "killed"
            first.tell(t, p.evaluate(np.asarray(t.x)))
        second = ensemble(p, cfg, batch=4, store=store)
        pending = second.ask()
        assert [t.key for t in pending] == [batch1[0].key, batch1[3].key]
        assert [t.x for t in pending] == [batch1[0].x, batch1[3].x]
        second.run()
        assert [(r.key, r.inputs, r.outputs) for r in second.records] == [
            (r.key, r.inputs, r.outputs) for r in ref.records
        ]


def test_a_store_written_with_other_settings_is_refused(tmp_path):
    p, cfg = LandingLike(), config(8, 1)
    with Store(tmp_path / "s.sqlite", run_id="r") as store:
        method = ensemble(p, cfg, batch=2, store=store)
        for t in method.ask():
            method.tell(t, p.evaluate(np.asarray(t.x)))
        method.tell(method.ask()[0], p.evaluate(np.asarray(method.ask()[0].x)))
        other = make_method(
            "ensemble", p, config=cfg, options={**FAST, "batch": 2, "members": 6}, store=store
        )
        with pytest.raises(RuntimeError, match="other inputs"):
            other.ask()


# ---------------------------------------------------------------------------------- CLI
def test_method_ensemble_through_the_cli_stores_only_in_bounds_points(tmp_path):
    out, cfg = tmp_path / "o", tmp_path / "c.toml"
    cfg.write_text("[method]\n" + "".join(f"{k} = {v}\n" for k, v in FAST.items()))
    argv = ["--problem", "quadratic", "--method", "ensemble", "--batch", "3", "--initial", "5"]
    argv += ["--iterations", "2", "--quiet", "--config", str(cfg), "--out", str(out)]
    assert main(argv) == 0
    res = json.loads((out / "results.json").read_text())
    assert res["method"]["name"] == "ensemble" and res["method"]["settings"]["batch"] == 3
    assert res["n_evaluations"] == 1 + 5 + 3 * 2 and res["iterations"] == 2
    with Store(out / "store.sqlite") as store:
        recs = store.records()
    X = np.asarray([r.inputs for r in recs])
    p = Quadratic()
    assert len(recs) == 12 and np.all(X >= p.bounds[:, 0]) and np.all(X <= p.bounds[:, 1])
    assert sum(r.key.startswith(ensemble_prefix(3)) for r in recs) == 6


@pytest.mark.parametrize(
    ("argv", "toml_text", "message"),
    [
        (["--method", "cmaes", "--batch", "2"], "", "--batch applies to --method ensemble"),
        (["--method", "ensemble", "--batch", "0"], "", "--batch"),
        (["--method", "ensemble"], "[method]\nbogus = 1\n", "method.bogus"),
        (["--method", "ensemble"], "[method]\nkappa = -1.0\n", "method.kappa"),
        (["--method", "ensemble"], "[method]\nmembers = 1\n", "method.members"),
        (["--method", "ensemble"], "[method]\ntr_length_min = 0.9\n", "tr_length_min"),
        (["--method", "ensemble"], "[method]\nacquisition = 'ucb'\n", "method.acquisition"),
        (["--method", "ensemble"], "[method]\ninitial_rule = 'grow'\n", "method.initial_rule"),
        (["--method", "ensemble"], "[method]\ninitial_tol = 1.5\n", "method.initial_tol"),
        (["--method", "ensemble"], "[method]\ninitial_max = -3\n", "method.initial_max"),
        (["--method", "ensemble"], "[loop]\nfailure_policy = 'penalty'\n", "classifier or exclude"),
    ],
)
def test_bad_ensemble_settings_exit_2(tmp_path, capsys, argv, toml_text, message):
    cfg = tmp_path / "c.toml"
    cfg.write_text(toml_text)
    args = ["--problem", "quadratic", "--config", str(cfg), "--out", str(tmp_path / "o")]
    assert main([*args, *argv]) == 2
    err = capsys.readouterr().err
    assert message in err and len(err.strip().splitlines()) == 1


def test_options_round_trip_through_the_flat_table():
    opts = EnsembleOptions.from_mapping({"batch": 4, "kappa": 2.0, "members": 6, "tr_fail_tol": 3})
    assert (opts.batch, opts.kappa, opts.ensemble.members, opts.trust_region.fail_tol) == (
        4,
        2.0,
        6,
        3,
    )
    assert EnsembleOptions.from_mapping(opts.to_dict()) == opts
    assert isinstance(ensemble(Quadratic(), config(4, 1)), EnsembleMethod)


ADAPTIVE = {"initial_rule": "adaptive", "initial_chunk": 6, "initial_max": 40, "initial_tol": 0.05}


def adaptive(problem, cfg, store=None, batch=1):
    opts = {**FAST, **ADAPTIVE, "batch": batch}
    return make_method("ensemble", problem, config=cfg, options=opts, store=store)


def test_adaptive_design_grows_by_chunks_until_the_out_of_bag_error_stops_falling():
    """The design continues the Sobol sequence in chunks of 6; it stops at the first chunk
    whose out-of-bag error fell by less than 5 % (or at initial_max); its extra points use
    query budget, so the run's simulations stay 1 + n_initial + max_iterations."""
    p = LandingLike()
    m = adaptive(p, config(11, 30))
    res = m.run()
    info = res.extra["initial_design"]
    sizes, errors = info["sizes"], info["oob_error"]
    steps = [b - a for a, b in zip(sizes[:-1], sizes[1:], strict=True)]
    assert sizes[0] == 11 and all(s == 6 for s in steps[:-1]) and 1 <= steps[-1] <= 6
    assert info["n_design"] == sizes[-1] > 11  # a smooth 13-input function: the error falls
    for a, b in zip(errors[:-2], errors[1:-1], strict=True):
        assert b < 0.95 * a  # every chunk but the last one grew the design ...
    assert sizes[-1] == 40 or errors[-1] >= 0.95 * errors[-2]  # ... the last one stopped it
    design = [r for r in m.records if r.key.startswith("initial/")]
    assert len(design) == info["n_design"]
    assert np.allclose([r.inputs for r in design], m.design[: len(design)])
    assert res.n_evaluations == len(m.records) == 1 + 11 + 30


def test_adaptive_design_resumes_to_the_same_run(tmp_path):
    p, cfg = LandingLike(), config(11, 12)
    ref = adaptive(p, cfg)
    ref.run()
    with Store(tmp_path / "s.sqlite", run_id="r") as store:
        first = adaptive(p, cfg, store=store)
        for _ in range(2):  # the first 11 + nominal, then the first chunk, then "killed"
            for t in first.ask():
                first.tell(t, p.evaluate(np.asarray(t.x)))
        assert len(first.records) == 1 + 11 + 6
        second = adaptive(p, cfg, store=store)
        res = second.run()
    assert res.extra["initial_design"] == ref.result().extra["initial_design"]
    assert [(r.key, r.inputs, r.outputs) for r in second.records] == [
        (r.key, r.inputs, r.outputs) for r in ref.records
    ]


def test_a_fixed_design_sharing_the_store_does_not_own_the_adaptive_points(tmp_path):
    p = LandingLike()
    with Store(tmp_path / "s.sqlite", run_id="r") as store:
        grown = adaptive(p, config(11, 20), store=store)
        grown.run()
        n_grown = grown.result().extra["initial_design"]["n_design"]
        assert n_grown > 11
        fixed = ensemble(p, config(11, 2), store=store)
        assert sum(r.key.startswith("initial/") for r in fixed.records) == 11
        sobol_run = make_method("sobol", p, config=config(11, 2), store=store)
        assert sum(r.key.startswith("initial/") for r in sobol_run.records) == 11
