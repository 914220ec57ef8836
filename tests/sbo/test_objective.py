"""Objective value and gradient against hand computation."""

import numpy as np
import pytest
import torch

from sbo.objective import Objective


def make():
    return Objective(
        targets=(2.0, 195.0, 2500.0), scales=(0.5, 5.0, 500.0), weights=(2.0, 1.0, 0.1)
    )


def test_value_by_hand():
    obj = make()
    y = np.array([1.5, 200.0, 2000.0])
    # (2*0.5/0.5 + 1*5/5 + 0.1*500/500) / 3
    assert obj(y) == pytest.approx((2.0 + 1.0 + 0.1) / 3)
    assert obj(np.array(obj.targets)) == 0.0


def test_penalty_by_hand():
    obj = Objective(targets=(0.0,), alpha=2.0)
    bounds = np.array([[0.0, 10.0], [-1.0, 1.0]])
    x = np.array([12.0, -1.5])  # violations 2/10 and 0.5/2
    assert obj(np.array([1.0]), x, bounds) == pytest.approx(1.0 + 2.0 * (0.2 + 0.25))
    assert obj(np.array([1.0]), np.array([5.0, 0.0]), bounds) == pytest.approx(1.0)


def test_batch_shape():
    obj = make()
    y = np.tile(np.array(obj.targets), (4, 5, 1))
    assert obj(y).shape == (4, 5)


def test_torch_matches_numpy_and_gradient_by_hand():
    obj = Objective(targets=(1.0, -2.0), scales=(2.0, 0.5), weights=(3.0, 1.0), alpha=1.5)
    bounds = np.array([[0.0, 1.0], [0.0, 4.0]])
    y = torch.tensor([2.0, -3.0], dtype=torch.float64, requires_grad=True)
    x = torch.tensor([1.5, 2.0], dtype=torch.float64, requires_grad=True)
    g = obj.torch(y, x, torch.from_numpy(bounds))
    assert float(g.detach()) == pytest.approx(obj(y.detach().numpy(), x.detach().numpy(), bounds))
    g.backward()
    # dg/dy_i = w_i sign(y_i - t_i) / (s_i n); dg/dx = +alpha/width above the box, 0 inside
    np.testing.assert_allclose(y.grad.numpy(), [3.0 / 2.0 / 2, -1.0 / 0.5 / 2])
    np.testing.assert_allclose(x.grad.numpy(), [1.5 / 1.0, 0.0])


def test_gradient_below_box_is_minus_alpha_over_width():
    obj = Objective(targets=(0.0,), alpha=1.0)
    x = torch.tensor([-0.5], dtype=torch.float64, requires_grad=True)
    obj.torch(
        torch.zeros(1, dtype=torch.float64), x, torch.tensor([[0.0, 2.0]], dtype=torch.float64)
    ).backward()
    assert float(x.grad) == pytest.approx(-0.5)


def test_from_mapping_and_validation():
    obj = Objective.from_mapping(("a", "b"), {"a": 1.0, "b": 2.0}, weights={"b": 0.5})
    assert obj.weights == (1.0, 0.5) and obj.scales == (1.0, 1.0)
    with pytest.raises(ValueError, match="unknown outputs"):
        Objective.from_mapping(("a",), {"a": 1.0, "c": 2.0})
    with pytest.raises(ValueError, match="missing"):
        Objective.from_mapping(("a", "b"), {"a": 1.0})
    with pytest.raises(ValueError, match="scales"):
        Objective(targets=(1.0,), scales=(0.0,))
    with pytest.raises(ValueError, match="expected 2"):
        Objective(targets=(1.0, 2.0), weights=(1.0,))
    with pytest.raises(ValueError, match="alpha"):
        Objective(targets=(1.0,), alpha=-1)
