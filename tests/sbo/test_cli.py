"""sbo.cli: the evaluator options, the seed rule and the store refusals shared by the commands."""

from __future__ import annotations

import argparse

import pytest

from sbo.cli import EvaluatorOptions, add_evaluator_options, add_seed_option, open_store
from sbo.config import SEED_LIMIT, ConfigError, LoopConfig, check_seed
from sbo.evaluators import SerialEvaluator
from sbo.problems.protocol import Outcome
from sbo.store.store import EvaluationRecord

OK = Outcome((1.0,), status="ok")


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"workers": 0}, "--workers must be >= 1, got 0"),
        ({"workers": -2}, "--workers must be >= 1, got -2"),
        ({"workers": True}, "--workers must be an integer, got True"),
        ({"workers": 1.5}, "--workers must be an integer, got 1.5"),
        ({"dask": ""}, "--dask must be 'local' or a scheduler address, got ''"),
        ({"dask": "  "}, "--dask must be 'local'"),
        ({"timeout_s": 0.0}, "--timeout must be a finite number of seconds > 0, got 0.0"),
        ({"timeout_s": -1.0}, "--timeout must be a finite number"),
        ({"timeout_s": float("nan")}, "--timeout must be a finite number"),
        ({"timeout_s": float("inf")}, "--timeout must be a finite number"),
    ],
)
def test_evaluator_options_refuse_naming_the_flag(kwargs, message):
    with pytest.raises(ConfigError, match="^" + message.replace("(", r"\(").replace(")", r"\)")):
        EvaluatorOptions(**kwargs)


def test_evaluator_options_open_an_evaluator():
    ev = EvaluatorOptions().open()
    try:
        assert isinstance(ev, SerialEvaluator)
    finally:
        ev.close()
    assert EvaluatorOptions(2, None, 1.5) == EvaluatorOptions(workers=2, timeout_s=1.5)


def test_seed_rule():
    assert check_seed(0, "--seed") == 0 and check_seed(SEED_LIMIT - 1, "--seed") == 2**31 - 1
    for bad in (-1, SEED_LIMIT, 2**63, 1.0, True, "3"):
        with pytest.raises(ConfigError, match=r"^loop\.seed must be an integer in \[0, 2\*\*31\)"):
            check_seed(bad, "loop.seed")
    with pytest.raises(ConfigError, match=r"loop\.seed"):
        LoopConfig(seed=2**31)


def test_shared_options_read_integers_only():
    p = argparse.ArgumentParser()
    add_evaluator_options(p, workers=None)
    add_seed_option(p, default=0, help="seed")
    args = p.parse_args(["--workers", "0", "--seed", "-5"])  # ranges: the dataclasses'
    assert (args.workers, args.dask, args.seed) == (0, None, -5)
    assert p.parse_args([]).workers is None


def test_open_store_refusals(tmp_path):
    path = tmp_path / "s.sqlite"
    with pytest.raises(ConfigError, match="--resume: store .* does not exist"):
        open_store(path, run_id="r", fingerprint={"a": 1}, resume=True)
    store = open_store(path, run_id="r", fingerprint={"a": 1}, resume=False)
    store.add(EvaluationRecord.from_outcome("initial/000000", "r", -1, "initial", 0, [0.0], OK))
    store.close()
    with pytest.raises(ConfigError) as exc:
        open_store(path, run_id="r", fingerprint={"a": 1}, resume=False, holds="flights",
                   instead="use another --out")  # fmt: skip
    assert str(exc.value) == (
        f"store {path} already holds 1 flights; pass --resume to continue it or use another --out"
    )
    with pytest.raises(ConfigError, match="different configuration") as exc:
        open_store(path, run_id="r", fingerprint={"a": 2}, resume=True)
    assert "\n" not in str(exc.value)
    with open_store(path, run_id="r", fingerprint={"a": 1}, resume=True) as store:
        assert len(store) == 1
    with open_store(path, run_id="r", fingerprint={"a": 1}, resume=False, overwrite=True) as store:
        assert len(store) == 0
    junk = tmp_path / "junk.sqlite"
    junk.write_bytes(b"\x00garbage" * 512)
    with pytest.raises(ConfigError, match="not a valid SQLite store"):
        open_store(junk, run_id="r", fingerprint={}, resume=False)
