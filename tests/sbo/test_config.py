"""sbo.config: every invalid value is a ConfigError (a ValueError) naming its TOML key and range."""

from __future__ import annotations

import pytest

from sbo.config import (
    ConfigError,
    HyperParams,
    LoopConfig,
    SearchConfig,
    StopConfig,
    TrainConfig,
    TuningConfig,
    from_dict,
)


@pytest.mark.parametrize(
    ("cls", "kwargs", "message"),
    [
        (HyperParams, {"n_layers": 9}, "hyper.n_layers must be in 1..8, got 9"),
        (HyperParams, {"width": 0}, "hyper.width must be in 1..4096, got 0"),
        (HyperParams, {"lr": 1.0}, "hyper.lr must be in (0, 1), got 1.0"),
        (HyperParams, {"batch_size": 0}, "hyper.batch_size must be >= 1, got 0"),
        (HyperParams, {"weight_decay": -1.0}, "hyper.weight_decay must be finite and >= 0"),
        (TrainConfig, {"max_epochs": 0}, "train.max_epochs must be >= 1, got 0"),
        (TrainConfig, {"patience": 0}, "train.patience must be >= 1, got 0"),
        (TrainConfig, {"threads": 0}, "train.threads must be >= 1, got 0"),
        (TrainConfig, {"val_fraction": 1.0}, "train.val_fraction must be in (0, 1), got 1.0"),
        (SearchConfig, {"starts": 0}, "search.starts must be >= 1, got 0"),
        (SearchConfig, {"steps": -1}, "search.steps must be >= 0, got -1"),
        (SearchConfig, {"lr": 0.0}, "search.lr must be > 0, got 0.0"),
        (SearchConfig, {"momentum": 1.0}, "search.momentum must be in [0, 1), got 1.0"),
        (SearchConfig, {"duplicate_tol": -1.0}, "search.duplicate_tol must be >= 0, got -1.0"),
        (SearchConfig, {"threads": 0}, "search.threads must be >= 1, got 0"),
        (TuningConfig, {"n_trials": -1}, "tuning.n_trials must be >= 0, got -1"),
        (TuningConfig, {"width": (0, 8)}, "tuning.width must be 0 < low <= high, got (0, 8)"),
        (TuningConfig, {"batch_sizes": ()}, "tuning.batch_sizes must be integers >= 1, got ()"),
        (StopConfig, {"patience": -1}, "stop.patience, min_improvement and repeat_tol"),
        (LoopConfig, {"n_initial": 1}, "loop.n_initial must be >= 2, got 1"),
        (LoopConfig, {"seed": -1}, "loop.seed must be an integer in [0, 2**31), got -1"),
    ],
)
def test_every_bad_value_is_a_config_error_naming_the_key(cls, kwargs, message):
    with pytest.raises(ConfigError) as exc:
        cls(**kwargs)
    assert str(exc.value) == message or str(exc.value).startswith(message), str(exc.value)
    assert isinstance(exc.value, ValueError)  # callers catching ValueError still work


def test_from_dict_passes_the_message_through():
    with pytest.raises(ConfigError, match=r"^search\.starts must be >= 1, got 0$"):
        from_dict(SearchConfig, {"starts": 0}, "search")
    with pytest.raises(ConfigError, match=r"^hyper\.n_layers must be in 1\.\.8, got 9$"):
        from_dict(HyperParams, {"n_layers": 9}, "hyper")
