"""Input search: stays in the box, finds the surrogate's brute-force minimum, skips evaluated points."""

import numpy as np
import torch

from sbo.objective import Objective
from sbo.search.input_search import InputSearch, SearchConfig, sobol


class Wavy1D:
    """A fixed differentiable 'surrogate' with three local minima on [-2, 2]."""

    def forward(self, x):
        return torch.sin(3 * x[..., :1]) + 0.3 * x[..., :1] ** 2


class Bowl2D:
    def forward(self, x):
        c = torch.tensor([0.7, -1.2], dtype=x.dtype)
        return torch.sum((x - c) ** 2, dim=-1, keepdim=True) + 0.3 * torch.sin(3 * x[..., :1])


def brute(model, obj, grid):
    with torch.no_grad():
        loss = obj.torch(model.forward(torch.from_numpy(grid))).numpy()
    return grid[np.argmin(loss)], loss.min()


def test_1d_equals_brute_force_minimum():
    bounds = np.array([[-2.0, 2.0]])
    obj = Objective(targets=(-3.0,))  # below min y: the loss is y + 3, minimised at min y
    res = InputSearch(SearchConfig(starts=16, steps=400, lr=0.005)).run(
        Wavy1D(), obj, bounds, seed=0
    )
    xb, lb = brute(Wavy1D(), obj, np.linspace(-2, 2, 20001)[:, None])
    assert abs(res.x[0] - xb[0]) < 1e-3
    assert res.loss <= lb + 1e-4


def test_2d_equals_brute_force_minimum_and_in_bounds():
    bounds = np.array([[-1.0, 1.0], [-1.0, 1.0]])  # the bowl's centre (0.7, -1.2) is outside
    obj = Objective(targets=(0.0,))
    res = InputSearch(SearchConfig(starts=32, steps=500, lr=0.005)).run(
        Bowl2D(), obj, bounds, seed=1
    )
    g = np.linspace(-1, 1, 401)
    grid = np.array(np.meshgrid(g, g, indexing="ij")).reshape(2, -1).T
    xb, lb = brute(Bowl2D(), obj, grid)
    assert np.all(res.candidates >= bounds[:, 0]) and np.all(res.candidates <= bounds[:, 1])
    np.testing.assert_allclose(res.x, xb, atol=1e-2)
    assert res.loss <= lb + 1e-4


def test_soft_penalty_alone_keeps_points_near_box():
    bounds = np.array([[-1.0, 1.0], [-1.0, 1.0]])
    obj = Objective(targets=(0.0,), alpha=10.0)
    cfg = SearchConfig(starts=16, steps=300, lr=0.005, clamp=False)
    res = InputSearch(cfg).run(Bowl2D(), obj, bounds, seed=0)
    assert np.all(res.candidates >= bounds[:, 0]) and np.all(res.candidates <= bounds[:, 1])
    assert res.x[1] < -0.95  # pushed to the edge nearest the outside optimum


def test_evaluated_points_are_not_proposed():
    bounds = np.array([[-2.0, 2.0]])
    obj = Objective(targets=(-3.0,))
    search = InputSearch(SearchConfig(starts=16, steps=300, lr=0.005))
    first = search.run(Wavy1D(), obj, bounds, seed=0)
    again = search.run(Wavy1D(), obj, bounds, seed=0, exclude=first.x[None, :])
    assert again.n_duplicates >= 1  # every start that reached the global minimum
    assert abs(again.x[0] - first.x[0]) > 0.5  # the next local minimum instead
    assert again.loss > first.loss
    everything = search.run(Wavy1D(), obj, bounds, seed=0, exclude=first.candidates)
    assert everything.x is None and everything.n_duplicates == 16


def test_sobol_seeded_in_box():
    b = np.array([[0.0, 1.0], [10.0, 20.0]])
    a = sobol(50, b, 3)
    np.testing.assert_array_equal(a, sobol(50, b, 3))
    assert np.all(a >= b[:, 0]) and np.all(a <= b[:, 1]) and a.shape == (50, 2)


class Gate:
    """A fixed differentiable feasibility penalty: grows with x0."""

    def penalty(self, x):
        return torch.nn.functional.softplus(4 * x[..., 0])


def test_recorder_sees_every_iterate_and_changes_nothing():
    bounds = np.array([[-1.0, 1.0], [-1.0, 1.0]])
    obj = Objective(targets=(0.0,))
    cfg = SearchConfig(starts=6, steps=25, lr=0.02)
    search = InputSearch(cfg)
    exclude = sobol(5, bounds, 9)
    kw = {"exclude": exclude, "feasibility": Gate(), "feasibility_weight": 0.5}
    ref = search.run(Bowl2D(), obj, bounds, 4, **kw)
    xs, losses = [], []

    def record(x, loss):
        xs.append(x)
        losses.append(loss)

    got = search.run(Bowl2D(), obj, bounds, 4, recorder=record, **kw)
    for name in ("x", "candidates", "losses", "start_index"):
        assert np.array_equal(getattr(got, name), getattr(ref, name)), name
    assert (got.loss, got.n_duplicates) == (ref.loss, ref.n_duplicates)
    paths, path_losses = np.stack(xs, axis=1), np.stack(losses, axis=1)
    assert paths.shape == (6, 26, 2) and path_losses.shape == (6, 26)
    assert np.array_equal(paths[:, 0], sobol(6, bounds, 4))
    assert np.all(paths >= bounds[:, 0]) and np.all(paths <= bounds[:, 1])  # clamped
    # each path ends where the search ends: its best iterate (first minimum) is the candidate
    # of its start, bit for bit
    best = paths[np.arange(6), np.argmin(path_losses, axis=1)]
    assert np.array_equal(best[ref.start_index], ref.candidates)
    assert sorted(ref.start_index.tolist()) == list(range(6))
