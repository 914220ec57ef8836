"""Argument types (``type=`` of :meth:`argparse.ArgumentParser.add_argument`) for integer options.

Each raises :class:`argparse.ArgumentTypeError`, which the parser prints as one line naming the
option, e.g. ``python -m sbo.montecarlo: error: argument --n: must be >= 1, got 0``.
"""

from __future__ import annotations

import argparse
from collections.abc import Callable

__all__ = ["int_at_least", "integer", "positive_int"]


def integer(text: str) -> int:
    """A whole number in decimal (``"12"``, ``"-3"``); its range is checked by whoever takes it.

    Examples
    --------
    >>> integer("12"), integer(" -3 ")
    (12, -3)
    """
    try:
        return int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not an integer") from None


def int_at_least(lo: int) -> Callable[[str], int]:
    """The argument type of an integer ``>= lo``.

    Examples
    --------
    >>> int_at_least(1)("3")
    3
    >>> int_at_least(1)("0")
    Traceback (most recent call last):
    ...
    argparse.ArgumentTypeError: must be >= 1, got 0
    """

    def parse(text: str) -> int:
        value = integer(text)
        if value < lo:
            raise argparse.ArgumentTypeError(f"must be >= {lo}, got {value}")
        return value

    return parse


#: An integer >= 1 (a count of flights, ...).
positive_int = int_at_least(1)
