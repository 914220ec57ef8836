"""Reusable contract tests: every Problem / Surrogate implementation's tests inherit these."""

from __future__ import annotations

import pickle

import numpy as np
import pytest
import torch

from sbo.problem import STATUSES, Outcome, Problem

__all__ = ["ProblemContract", "SurrogateContract"]


class ProblemContract:
    """What every :class:`sbo.Problem` must satisfy. Provide a ``problem`` fixture."""

    @pytest.fixture
    def problem(self) -> Problem:  # pragma: no cover - overridden
        raise NotImplementedError

    def test_is_problem(self, problem):
        assert isinstance(problem, Problem)

    def test_shapes(self, problem):
        b = np.asarray(problem.bounds, dtype=float)
        assert b.shape == (len(problem.input_names), 2)
        assert np.all(b[:, 0] < b[:, 1])
        assert len(set(problem.input_names)) == len(problem.input_names)
        assert len(problem.output_names) >= 1

    def test_evaluate_centre(self, problem):
        x = np.asarray(problem.bounds, dtype=float).mean(axis=1)
        out = problem.evaluate(x)
        assert isinstance(out, Outcome)
        assert out.status in STATUSES
        assert out.wall_s >= 0
        if out.ok:
            assert len(out.y) == len(problem.output_names)
            assert np.all(np.isfinite(out.y))

    def test_deterministic(self, problem):
        x = np.asarray(problem.bounds, dtype=float).mean(axis=1)
        a, b = problem.evaluate(x), problem.evaluate(x)
        assert (a.status, a.y) == (b.status, b.y)

    def test_picklable(self, problem):
        clone = pickle.loads(pickle.dumps(problem))
        assert tuple(clone.input_names) == tuple(problem.input_names)
        np.testing.assert_array_equal(clone.bounds, problem.bounds)

    def test_never_raises_in_box(self, problem):
        b = np.asarray(problem.bounds, dtype=float)
        for x in (b[:, 0], b[:, 1]):
            assert problem.evaluate(x).status in STATUSES


class SurrogateContract:
    """What every surrogate must satisfy. Provide a ``make_surrogate`` fixture (a factory)."""

    @pytest.fixture
    def make_surrogate(self):  # pragma: no cover - overridden
        raise NotImplementedError

    @pytest.fixture
    def data(self):
        rng = np.random.default_rng(0)
        X = rng.uniform(-1, 1, size=(120, 3)) * np.array([1.0, 10.0, 100.0])
        Y = np.c_[np.sin(X[:, 0]) + X[:, 1] / 10, (X[:, 2] / 100) ** 2]
        return X, Y

    def test_fit_predict_shapes(self, make_surrogate, data):
        X, Y = data
        s = make_surrogate().fit(X, Y, seed=0)
        assert s.predict(X).shape == Y.shape
        assert s.predict(X[0]).shape == (Y.shape[1],)

    def test_forward_differentiable(self, make_surrogate, data):
        X, Y = data
        s = make_surrogate().fit(X, Y, seed=0)
        x = torch.tensor(X[:5], dtype=torch.float64, requires_grad=True)
        s.forward(x).sum().backward()
        assert x.grad is not None and x.grad.shape == x.shape
        assert torch.all(torch.isfinite(x.grad))
        np.testing.assert_allclose(s.forward(x).detach().numpy(), s.predict(X[:5]), rtol=1e-9)

    def test_deterministic_per_seed_fresh_per_new_seed(self, make_surrogate, data):
        X, Y = data
        a = make_surrogate().fit(X, Y, seed=3).predict(X)
        b = make_surrogate().fit(X, Y, seed=3).predict(X)
        c = make_surrogate().fit(X, Y, seed=4).predict(X)
        np.testing.assert_array_equal(a, b)
        assert not np.array_equal(a, c)

    def test_no_global_torch_state(self, make_surrogate, data):
        X, Y = data
        threads, rng_state = torch.get_num_threads(), torch.random.get_rng_state()
        make_surrogate().fit(X, Y, seed=0)
        assert torch.get_num_threads() == threads
        assert torch.equal(torch.random.get_rng_state(), rng_state)

    def test_learns_better_than_mean(self, make_surrogate, data):
        X, Y = data
        s = make_surrogate().fit(X, Y, seed=0)
        mae = np.abs(s.predict(X) - Y).mean(0)
        assert np.all(mae < 0.5 * np.abs(Y - Y.mean(0)).mean(0))
