"""Every optimiser behind ``--method``: runs through the product's CLI, stores in-bounds points
under its own keys, names itself in results.json, reproduces the old baselines, and handles
injected failures (a region of the box that always fails)."""

import json
import math

import numpy as np
import pytest

from sbo.config import LoopConfig, SearchConfig, StopConfig, TuningConfig
from sbo.methods import METHODS, baseline_seed, make_method
from sbo.methods.baselines import (
    BoTorchGP,
    CMAESResample,
    CMAESSearch,
    SobolSearch,
    record_loss,
    record_outputs,
    to_physical,
    to_unit,
)
from sbo.optimize import main
from sbo.problems.analytic import Quadratic
from sbo.problems.protocol import Outcome
from sbo.store.keys import baseline_key, baseline_prefix, is_initial_data
from sbo.store.records import EvaluationRecord
from sbo.store.store import Store

#: small acquisition optimisations so the suite stays fast
FAST = {
    "botorch": {"num_restarts": 2, "raw_samples": 64, "maxiter": 30},
    "botorch-exclude": {"num_restarts": 2, "raw_samples": 64, "maxiter": 30},
    "botorch-constrained": {"num_restarts": 2, "raw_samples": 64, "maxiter": 30},
    "botorch-composite": {"num_restarts": 2, "raw_samples": 32, "mc_samples": 16, "maxiter": 30},
    "turbo": {"n_candidates": 512},
    "scbo": {"n_candidates": 512},
}
#: (the ensemble's tests: tests/sbo/methods/test_ensemble_method.py)
BASELINES = [m for m in METHODS if m not in ("surrogate", "ensemble")]
CHEAP = [m for m in BASELINES if not m.startswith("hebo")]  # HEBO: ~5 s per proposal


def hebo_or_skip(name):
    if name.startswith("hebo"):
        pytest.importorskip("hebo", reason="optional extra 'hebo' not installed")


def toml(tmp_path, name, extra=""):
    opts = "".join(f"{k} = {v}\n" for k, v in FAST.get(name, {}).items())
    path = tmp_path / f"{name}.toml"
    path.write_text(("[method]\n" + opts if opts else "") + extra)
    return str(path)


class HalfPlane(Quadratic):
    """Quadratic with its optimum (0.3, -0.2) next to a failing half-plane x0 > 0.4."""

    name = "quadratic-halfplane"
    failure_statuses = ("crashed",)
    default_tolerances = None

    def evaluate(self, x):
        if x[0] > 0.4:
            return Outcome.failure("crashed", "failing half-plane x0 > 0.4")
        return super().evaluate(x)


def config(n_initial, budget, seed=0):
    stop = StopConfig(tolerances=None, patience=0, repeat_tol=0.0)
    return LoopConfig(
        n_initial=n_initial,
        max_iterations=budget,
        seed=seed,
        stop=stop,
        tuning=TuningConfig(n_trials=0),
    )


# ---------------------------------------------------------------------------------- the CLI
@pytest.mark.parametrize("name", BASELINES)
def test_every_method_runs_through_the_cli(tmp_path, name):
    hebo_or_skip(name)
    out = tmp_path / "o"
    budget = 2 if name.startswith("hebo") else 4
    argv = ["--problem", "quadratic", "--method", name, "--initial", "8", "--quiet"]
    argv += ["--iterations", str(budget), "--config", toml(tmp_path, name), "--out", str(out)]
    assert main(argv) == 0
    res = json.loads((out / "results.json").read_text())
    assert res["method"]["name"] == name and res["method"]["settings"]["seed"] >= 0
    assert res["n_initial"] == 8 and res["iterations"] >= 1
    p = Quadratic()
    with Store(out / "store.sqlite") as store:
        recs = store.records()
    queries = [r for r in recs if not is_initial_data(r.key)]
    assert len(recs) == 9 + res["iterations"] and len(queries) == res["iterations"]
    assert all(r.key.startswith(baseline_prefix(name)) and r.source == "baseline" for r in queries)
    X = np.asarray([r.inputs for r in recs])
    assert np.all(X >= p.bounds[:, 0]) and np.all(X <= p.bounds[:, 1])
    assert [h["key"] for h in res["history"]] == [r.key for r in queries]
    assert (out / "report.md").exists() and (out / "evaluations.csv").exists()


def test_default_method_is_the_surrogate_and_named(tmp_path):
    out = tmp_path / "o"
    argv = ["--problem", "quadratic", "--initial", "8", "--iterations", "2", "--trials", "0"]
    assert main([*argv, "--starts", "8", "--steps", "20", "--quiet", "--out", str(out)]) == 0
    res = json.loads((out / "results.json").read_text())
    assert res["method"]["name"] == "surrogate"
    assert res["method"]["settings"]["failure_policy"] == "classifier"


def test_method_from_the_config_file(tmp_path):
    out = tmp_path / "o"
    cfg = toml(tmp_path, "cmaes", '[run]\nmethod = "cmaes"\n')
    assert main(["--problem", "quadratic", "--initial", "8", "--iterations", "2", "--quiet",
                 "--config", cfg, "--out", str(out)]) == 0  # fmt: skip
    assert json.loads((out / "results.json").read_text())["method"]["name"] == "cmaes"


@pytest.mark.parametrize(
    "argv, toml_text, message",
    [
        (["--method", "nope"], "", "unknown --method"),
        (["--method", "cmaes"], "[method]\nbogus = 1\n", "bogus"),
        (["--method", "cmaes"], "[method]\nsigma0 = -1.0\n", "sigma0"),
        ([], "[method]\nsigma0 = 0.1\n", "not 'surrogate'"),
    ],
)
def test_bad_method_exits_2(tmp_path, capsys, argv, toml_text, message):
    cfg = tmp_path / "c.toml"
    cfg.write_text(toml_text)
    args = ["--problem", "quadratic", "--config", str(cfg), "--out", str(tmp_path / "o")]
    assert main([*args, *argv]) == 2
    assert message in capsys.readouterr().err


# ---------------------------------------------------------------------------------- legacy
def ask_tell(problem, baseline, init, budget):
    """The old benchmark's drive of a baseline (its ``run_baseline``, without a store): start on
    the initial data, then ask, simulate and tell ``budget`` times; the queries' records."""
    bounds, obj, n = problem.bounds, problem.default_objective(), len(problem.output_names)
    U0 = to_unit(np.asarray([r.inputs for r in init]), bounds)
    Y0 = np.asarray([record_outputs(r, n) for r in init])
    baseline.start(U0, [record_loss(r, obj) for r in init], Y0)
    out = []
    for i in range(budget):
        u = baseline.ask()
        x = tuple(to_physical(u, bounds))
        key = baseline_key(baseline.name, i)
        rec = EvaluationRecord.from_outcome(key, "r", i, "baseline", 0, x, problem.evaluate(x))
        baseline.tell(u, record_loss(rec, obj), record_outputs(rec, n))
        out.append(rec)
    return out


@pytest.mark.parametrize("name", ["sobol", "botorch", "cmaes"])
def test_old_baselines_reproduce_the_benchmarks_proposals(name):
    """``--method sobol|botorch|cmaes`` proposes what the benchmark's run_baseline did (for
    ``botorch``: analytic LogEI, ``acquisition = "qlogei"``, not the class's qLogNEI default)."""
    p, cfg = Quadratic(), config(10, 4, seed=2)
    method = make_method(name, p, config=cfg, options=FAST.get(name))
    method.run()
    init = sorted((r for r in method.records if is_initial_data(r.key)), key=lambda r: r.key)
    opts = {**baseline_seed(name, cfg), **FAST.get(name, {})}
    if name == "botorch":
        opts["acquisition"] = "qlogei"  # what the benchmark ran
    cls = {"sobol": SobolSearch, "botorch": BoTorchGP, "cmaes": CMAESSearch}[name]
    old = cls(2, opts.pop("seed"), **opts)
    ref = ask_tell(p, old, init, 4)
    got = [r for r in method.records if not is_initial_data(r.key)]
    assert [r.inputs for r in got] == [r.inputs for r in ref]


def test_the_old_botorch_variants_keep_logei_and_the_others_default_to_qlognei():
    """``botorch`` / ``botorch-exclude`` are the first study's baselines: LogEI, so its numbers
    reproduce; ``botorch-constrained`` / ``-composite`` take the class default, qLogNEI; a
    ``[method]`` option overrides either."""
    cfg = config(10, 4, seed=2)
    acq = {
        name: make_method(name, Quadratic(), config=cfg).baseline.acquisition
        for name in ("botorch", "botorch-exclude", "botorch-constrained", "botorch-composite")
    }
    assert acq == {
        "botorch": "qlogei",
        "botorch-exclude": "qlogei",
        "botorch-constrained": "qlognei",
        "botorch-composite": "qlognei",
    }
    m = make_method("botorch", Quadratic(), config=cfg, options={"acquisition": "qlognei"})
    assert m.baseline.acquisition == "qlognei"


# ---------------------------------------------------------------------------------- failures
def in_failing_region(records, margin=0.0):
    """Inputs in the failing half-plane, deeper than ``margin`` (x units) past its edge."""
    return np.array([r.inputs[0] > 0.4 + margin for r in records])


@pytest.mark.parametrize(
    "name, max_share",
    [
        ("botorch-constrained", 0.125),
        ("botorch-composite", 0.125),
        ("cmaes-resample", 0.25),
        ("surrogate", 0.125),
        ("turbo", 0.125),
        ("scbo", 0.125),
        pytest.param("hebo-constrained", 0.25, marks=pytest.mark.slow),
    ],
)
def test_failure_aware_methods_stop_proposing_in_the_failing_region(name, max_share):
    """Injected failures (half-plane x0 > 0.4, 30 % of the box, 0.1 from the optimum): the share
    of the later proposals that go into it by more than 0.1 (5 % of the box width) stays low;
    Sobol search, blind to failures, puts ~25 % of its points there. (Proposals just past the
    edge are the methods refining the boundary next to the optimum, as they should.)"""
    hebo_or_skip(name)
    p = HalfPlane()
    cfg = config(10, 16).replace(search=SearchConfig(starts=16, steps=60))
    method = make_method(name, p, config=cfg, options=FAST.get(name))
    res = method.run()
    queries = [r for r in method.records if not is_initial_data(r.key)]
    assert len(queries) == 16
    fails = ~np.array([r.ok for r in queries])
    np.testing.assert_array_equal(fails, in_failing_region(queries))  # failures where injected
    later = in_failing_region(queries[8:], margin=0.1)
    assert later.mean() <= max_share, (name, later.astype(int).tolist())
    assert math.isfinite(res.best.loss)


def test_constrained_botorch_improves_next_to_a_failing_half_plane():
    """Must improve: the optimum is feasible, 0.1 from the failing half-plane."""
    p = HalfPlane()
    method = make_method("botorch-constrained", p, config=config(8, 15), options=FAST["botorch"])
    res = method.run()
    initial_best = res.extra["initial_best_loss"]
    assert res.best.loss < 0.5 * initial_best
    assert res.best.loss < 0.01  # (x - optimum)^2 < 0.01: within 0.1 of it
    assert res.best.key.startswith(baseline_prefix("botorch-constrained"))


def test_constrained_hebo_is_hebo_until_a_failure_is_seen():
    """Same data and seed: without failures hebo-constrained proposes exactly what hebo does."""
    pytest.importorskip("hebo", reason="optional extra 'hebo' not installed")
    p, cfg = Quadratic(), config(8, 2, seed=1)
    got = {}
    for name in ("hebo", "hebo-constrained"):
        method = make_method(name, p, config=cfg)
        method.run()
        got[name] = [r.inputs for r in method.records if not is_initial_data(r.key)]
    assert len(got["hebo"]) == 2 and got["hebo"] == got["hebo-constrained"]


def test_constrained_hebo_options_are_checked():
    pytest.importorskip("hebo", reason="optional extra 'hebo' not installed")
    from sbo.methods.baselines import HEBOConstrained

    with pytest.raises(ValueError, match="candidates"):
        HEBOConstrained(2, 0, candidates=1)
    with pytest.raises(ValueError, match="p_min"):
        HEBOConstrained(2, 0, p_min=1.0)


def test_cmaes_resample_replaces_failed_candidates():
    b = CMAESResample(2, 0, sigma0=0.3)
    b.start(np.array([[0.5, 0.5], [0.2, 0.2]]), [1.0, 2.0])
    n_pop = b._es.population_size
    for _ in range(n_pop):  # every candidate fails: resampled, no generation told yet
        b.tell(b.ask(), math.inf)
    assert b._es.generation == 0 and b.n_resampled == n_pop
    for _ in range(n_pop):  # past max_resamples: ranked last, the generation completes
        b.tell(b.ask(), math.inf)
    assert b._es.generation == 1


def test_methods_share_the_initial_data_and_keep_their_own_keys(tmp_path):
    p = HalfPlane()
    with Store(tmp_path / "s.sqlite", run_id="r") as store:
        for name in ("sobol", "cmaes-resample"):
            make_method(name, p, config=config(8, 3), store=store).run()
        keys = [r.key for r in store.records()]
    assert len(keys) == 9 + 6
    assert sum(k.startswith(baseline_prefix("sobol")) for k in keys) == 3
    assert sum(k.startswith(baseline_prefix("cmaes-resample")) for k in keys) == 3
