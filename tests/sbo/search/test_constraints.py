"""Output constraints in the search: the constrained search takes a feasible point over a
lower-loss infeasible one; with no feasible record it maximises the smallest margin; the
product's methods and the composite BoTorch baseline say which mode they ran in."""

from __future__ import annotations

import numpy as np
import pytest
import torch

from sbo.config import LoopConfig, SearchConfig, StopConfig, TuningConfig
from sbo.methods import make_method
from sbo.problems.protocol import Outcome
from sbo.problems.robust import robust_objective
from sbo.search.constraints import (
    Constraints,
    constraint_indices,
    feasible,
    mode_of,
    rank_key,
)
from sbo.search.input_search import InputSearch


class Toy:
    """loss (x0 - 0.9)^2 + (x1 - 0.9)^2, lowest at (0.9, 0.9); constraint c = 0.5 - x0 >= 0.

    The constrained optimum is (0.5, 0.9) (loss 0.16); every point with x0 > 0.5 is infeasible.
    ``offset`` shifts the constraint (c = offset - x0: with offset < 0 nothing is feasible).
    """

    input_names = ("x0", "x1")
    output_names = ("loss", "c")
    constraint_outputs = ("c",)
    bounds = np.array([[0.0, 1.0], [0.0, 1.0]])
    nominal = np.array([0.9, 0.9])

    def __init__(self, offset: float = 0.5) -> None:
        self.offset = offset

    def default_objective(self):
        return robust_objective(self.output_names)

    def forward(self, x: torch.Tensor) -> torch.Tensor:  # an exact "surrogate"
        loss = (x[..., 0] - 0.9) ** 2 + (x[..., 1] - 0.9) ** 2
        return torch.stack([loss, self.offset - x[..., 0]], dim=-1)

    def evaluate(self, x) -> Outcome:
        y = self.forward(torch.as_tensor(np.asarray(x, dtype=float)))
        return Outcome(tuple(float(v) for v in y))


def test_rank_and_mode():
    idx = (1,)
    assert feasible((1.0, 0.0), idx) and not feasible((0.0, -0.1), idx)
    assert mode_of([(0.1, -1.0), None], idx) == "max-margin"
    assert mode_of([(0.1, -1.0), (5.0, 0.2)], idx) == "constrained"
    keys = sorted([rank_key((0.1, -0.5), 0.1, idx), rank_key((5.0, 0.2), 5.0, idx),
                   rank_key((0.2, -0.1), 0.2, idx), rank_key(None, np.inf, idx)])  # fmt: skip
    assert keys == [(0, 5.0), (1, 0.1), (1, 0.5), (2, 0.0)]
    assert constraint_indices(Toy()) == (1,)


def test_constrained_search_picks_the_feasible_point_over_the_lower_loss_one():
    p = Toy()
    search = InputSearch(SearchConfig(starts=16, steps=300, lr=0.05))
    free = search.run(p, p.default_objective(), p.bounds, seed=0)
    assert free.x == pytest.approx([0.9, 0.9], abs=0.02)  # unconstrained: infeasible
    cons = Constraints((1,), "constrained")
    found = search.run(p, p.default_objective(), p.bounds, seed=0, constraints=cons)
    assert found.x[0] <= 0.5 + 1e-3 and found.x[0] == pytest.approx(0.5, abs=0.03)
    assert found.x[1] == pytest.approx(0.9, abs=0.08)
    assert found.loss == pytest.approx(0.16, abs=0.02) and free.loss < 0.01


def test_max_margin_search_goes_for_the_largest_smallest_margin():
    p = Toy(offset=-0.5)  # nothing feasible: c = -0.5 - x0, largest at x0 = 0
    cons = Constraints((1,), "max-margin")
    search = InputSearch(SearchConfig(starts=8, steps=200, lr=0.05))
    found = search.run(p, p.default_objective(), p.bounds, seed=0, constraints=cons)
    assert found.x[0] == pytest.approx(0.0, abs=1e-6)


def _config(n_initial=12, iterations=3):
    stop = StopConfig(tolerances=None, patience=0, repeat_tol=0.0)
    return LoopConfig(
        n_initial=n_initial,
        max_iterations=iterations,
        seed=0,
        stop=stop,
        tuning=TuningConfig(n_trials=0),
        search=SearchConfig(starts=16, steps=100),
    )


@pytest.mark.parametrize("name", ["surrogate", "ensemble"])
def test_the_product_methods_end_feasible_and_say_constrained(name):
    p = Toy()
    options = {"members": 3, "starts": 16, "steps": 60} if name == "ensemble" else None
    if name == "ensemble":
        from sbo.methods.ensemble import EnsembleOptions

        if "members" not in EnsembleOptions.__dataclass_fields__:
            options = None
    cfg = _config()
    if name == "ensemble":
        cfg = cfg.replace(failure_policy="classifier")
    m = make_method(name, p, config=cfg, options=options)
    res = m.run()
    assert res.best is not None and res.best.outputs["c"] >= 0  # the nominal (0.9, 0.9) is not
    lower = [r for r in m.records if r.ok and r.outputs[0] < res.best.loss]
    assert any(r.outputs[1] < 0 for r in lower)  # a lower-loss infeasible point exists
    info = res.extra["constraints"]
    assert info["outputs"] == ["c"] and info["mode"] == "constrained"
    assert set(info["modes"]) == {"constrained"} and info["n_feasible"] >= 1


def test_with_nothing_feasible_the_loop_runs_max_margin():
    p = Toy(offset=-0.5)
    m = make_method("surrogate", p, config=_config(iterations=2))
    res = m.run()
    info = res.extra["constraints"]
    assert info["mode"] == "max-margin" and info["modes"] == ["max-margin", "max-margin"]
    assert info["n_feasible"] == 0
    assert res.best.outputs["c"] == max(r.outputs[1] for r in m.records if r.ok)
    assert res.history[-1].key.startswith("iter/")


def test_the_composite_botorch_baseline_takes_the_constraints():
    pytest.importorskip("botorch")
    p = Toy()
    opts = {"num_restarts": 2, "raw_samples": 64, "maxiter": 30, "mc_samples": 16}
    m = make_method("botorch-composite", p, config=_config(n_initial=10, iterations=3),
                    options=opts)  # fmt: skip
    assert m.baseline.constraint_indices == (1,)
    res = m.run()
    info = res.extra["constraints"]
    assert info["modes"] == ["constrained"] * 3
    assert res.best.outputs["c"] >= 0
