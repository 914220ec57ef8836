"""``--async N``: N proposals at once, each from its lagged information set.

Checked: every stored query is exactly what the method proposes from the records of the queries
``<= i - N`` (recomputed here in this process, on a store holding only those); the same seed
gives the same store twice; it differs from the synchronous run (another algorithm); the
surrogate's proposals wait for their tuning and use it; methods without it and bad values are
refused in one line (exit 2). The kill -9 resume with proposals in flight is in
tests/sbo/methods/test_resume.py."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from sbo.config import ConfigError, LoopConfig, StopConfig, TuningConfig
from sbo.landing.optimize_cli import MAX_LANES, RunSettings
from sbo.landing.standin import LandingLike
from sbo.methods import make_method
from sbo.methods.asynchronous import information_set
from sbo.optimize import main
from sbo.problems.analytic import Quadratic
from sbo.store.keys import hyper_meta_key, is_initial_data
from sbo.store.store import MEMORY, Store

FAST = {"members": 4, "width": 16, "epochs": 60, "starts": 16, "steps": 30}


def config(n_initial=8, iterations=4, trials=0):
    stop = StopConfig(tolerances=None, patience=0, repeat_tol=0.0)
    return LoopConfig(
        n_initial=n_initial,
        max_iterations=iterations,
        stop=stop,
        tuning=TuningConfig(n_trials=trials),
    )


def rows(loop):
    return [(r.key, r.inputs, r.outputs, r.status) for r in loop.records]


def recomputed(loop, i):
    """Query ``i``'s task proposed in this process by a fresh synchronous copy of ``loop``'s
    method on a store holding only ``i``'s information set (and the metadata it reads)."""
    store = Store(MEMORY, run_id=loop.run_id)
    for rec in information_set(loop, i, loop.lanes):
        store.add(rec)
    for key in loop.lane_meta_keys(i):
        if loop._get_meta(key) is not None:
            store.put_meta(key, loop._get_meta(key))
    copy = type(loop)(loop.problem, loop.objective, loop.config, store=store, **loop.lane_kwargs())
    tasks, reason = copy._screen.queries(lambda: copy.async_tasks(i))
    assert reason is None
    return tasks[0]


def test_each_query_is_the_proposal_of_its_lagged_information_set():
    problem, lanes = LandingLike(), 3  # (2 lanes: the next test)
    loop = make_method("ensemble", problem, config=config(), options=FAST, lanes=lanes)
    res = loop.run()
    assert res.iterations == 4 and res.stop_reason == "max_iterations"
    queries = [r for r in loop.records if not is_initial_data(r.key)]
    assert len(queries) == 4
    for i, rec in enumerate(queries):
        info = information_set(loop, i, lanes)
        seen = {r.key for r in info if not is_initial_data(r.key)}
        assert seen == {loop.query_key(j) for j in range(i - lanes + 1)}
        task = recomputed(loop, i)
        assert task.key == rec.key
        np.testing.assert_allclose(task.x, rec.inputs, rtol=0, atol=1e-12)


def test_same_seed_same_run_and_not_the_synchronous_one():
    problem = Quadratic()
    runs = [
        make_method("ensemble", problem, config=config(), options=FAST, lanes=lanes)
        for lanes in (2, 2, 1)
    ]
    for loop in runs:
        loop.run()
    a, b, sync = (rows(loop) for loop in runs)
    assert a == b
    assert len(a) == len(sync) == 1 + 8 + 4

    def design(r):
        return [row for row in r if is_initial_data(row[0])]

    def queries(r):
        return [row for row in r if not is_initial_data(row[0])]

    assert design(a) == design(sync)
    assert queries(a)[0] == queries(sync)[0]  # query 0 sees the design in both
    assert queries(a)[1:] != queries(sync)[1:]  # later ones another information set


def test_the_surrogate_waits_for_its_tuning_and_proposes_from_it():
    problem = Quadratic()
    cfg = config(n_initial=10, iterations=4, trials=2).replace(retune_every=2)
    cfg = cfg.replace(search=cfg.search.__class__(starts=8, steps=40))
    loop = make_method("surrogate", problem, config=cfg, lanes=2)
    res = loop.run()
    assert res.iterations == 4
    assert loop.async_dependencies(1) == (0,) and loop.async_dependencies(3) == (2,)
    assert loop.async_dependencies(2) == ()  # query 2 tunes itself
    tuned = [loop._get_meta(hyper_meta_key(t)) for t in (0, 2)]
    assert all(t is not None and "hyper" in t for t in tuned)
    for i, rec in enumerate(r for r in loop.records if r.key.startswith("iter/")):
        task = recomputed(loop, i)
        np.testing.assert_allclose(task.x, rec.inputs, rtol=0, atol=1e-12)


def test_methods_without_asynchronous_proposals_refuse_lanes():
    with pytest.raises(ValueError, match="does not propose asynchronously"):
        make_method("sobol", Quadratic(), config=config(), lanes=2)
    with pytest.raises(ValueError, match="does not propose asynchronously"):
        make_method("ensemble", Quadratic(), config=config(), options={"batch": 2}, lanes=2)
    with pytest.raises(ValueError, match="lanes"):
        make_method("ensemble", Quadratic(), config=config(), lanes=0)


@pytest.mark.parametrize(
    "extra, text",
    [
        (["--async", "0"], "--async must be an integer in [1, 64], got 0"),
        (["--async", "2", "--method", "turbo"], "--async 2 applies to --method surrogate or"),
        (["--async", "2", "--method", "ensemble", "--batch", "4"], "not 'ensemble' with batch 4"),
    ],
)
def test_cli_refuses_bad_async_in_one_line(tmp_path, capsys, extra, text):
    args = ["--problem", "quadratic", "--initial", "4", "--iterations", "1", "--quiet"]
    assert main([*args, *extra, "--out", str(tmp_path)]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and text in err


@settings(max_examples=40, deadline=None)
@given(st.integers(min_value=-5, max_value=3 * MAX_LANES))
def test_lanes_range(n):
    if 1 <= n <= MAX_LANES:
        assert RunSettings(lanes=n).lanes == n
    else:
        with pytest.raises(ConfigError, match=r"--async must be an integer in \[1, 64\]"):
            RunSettings(lanes=n)


LANE_FAILS = '''import os

from sbo.problems.analytic import Quadratic


class FailsInLane(Quadratic):
    """A quadratic that cannot be loaded in another process (as a lane would load it)."""

    def __init__(self):
        super().__init__()
        self.home = os.getpid()

    def __setstate__(self, state):
        if state["home"] != os.getpid():
            raise RuntimeError("cannot load this problem here")
        self.__dict__.update(state)
'''


def test_a_lane_that_cannot_start_ends_the_run_with_one_error(tmp_path, monkeypatch):
    (tmp_path / "lanefails.py").write_text(LANE_FAILS)
    monkeypatch.syspath_prepend(str(tmp_path))
    from lanefails import FailsInLane

    loop = make_method("ensemble", FailsInLane(), config=config(), options=FAST, lanes=2)
    with pytest.raises(RuntimeError, match="a lane process died while proposing query 0"):
        loop.run()
    assert loop.stop_reason is None and len(loop.simulated()) == 1 + 8  # the design is kept
