"""cli_common: the one-line parser and the integer argument types of every command line."""

from __future__ import annotations

import argparse

import pytest

from cli_common import (
    USAGE_ERROR,
    OneLineParser,
    error_line,
    fail,
    int_at_least,
    integer,
    positive_int,
)


def _parser() -> OneLineParser:
    p = OneLineParser(prog="python -m demo")
    p.add_argument("--n", type=positive_int, default=1)
    p.add_argument("--k", type=int_at_least(0), default=0)
    p.add_argument("--seed", type=integer, default=0)
    p.add_argument("--level", choices=("none", "light"))
    return p


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (["--n", "0"], "argument --n: must be >= 1, got 0"),
        (["--n", "x"], "argument --n: 'x' is not an integer"),
        (["--n", "1.5"], "argument --n: '1.5' is not an integer"),
        (["--k", "-1"], "argument --k: must be >= 0, got -1"),
        (["--seed", ""], "argument --seed: '' is not an integer"),
        (["--level", "storm"], "argument --level: invalid choice: 'storm'"),
        (["--bogus"], "unrecognized arguments: --bogus"),
        (["--n"], "argument --n: expected one argument"),
    ],
)
def test_bad_input_is_one_line_and_exit_2(capsys, argv, message):
    with pytest.raises(SystemExit) as exc:
        _parser().parse_args(argv)
    assert exc.value.code == USAGE_ERROR == 2
    err = capsys.readouterr().err
    assert err.startswith("python -m demo: error: ") and message in err
    assert err.count("\n") == 1 and "usage:" not in err, err


def test_good_input():
    args = _parser().parse_args(["--n", "3", "--k", "0", "--seed", "-7", "--level", "light"])
    assert (args.n, args.k, args.seed, args.level) == (3, 0, -7, "light")


def test_int_at_least_is_the_rule_of_the_named_types():
    assert positive_int("1") == 1 and int_at_least(0)("0") == 0
    assert int_at_least(5)("5") == 5
    with pytest.raises(argparse.ArgumentTypeError, match="must be >= 5, got 4"):
        int_at_least(5)("4")
    with pytest.raises(argparse.ArgumentTypeError, match="must be >= 1, got 0"):
        positive_int("0")


def test_error_line_and_fail(capsys):
    assert error_line(ValueError("first\nsecond")) == "first"
    assert error_line(KeyError()) == "KeyError"
    assert error_line("  text \n") == "text"
    assert fail("python -m demo", OSError("disk full\nmore"), 1) == 1
    assert capsys.readouterr().err == "python -m demo: error: disk full\n"
