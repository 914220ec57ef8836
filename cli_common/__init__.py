"""Command-line helpers shared by every command of the project (the layer below :mod:`alip`).

``python -m alip``, ``python -m twin``, ``python -m sbo.optimize``, ``python -m sbo.montecarlo``
and the scripts build their parsers from :class:`OneLineParser` (bad input: one line, exit 2)
and read integer options with the types of :mod:`cli_common.argtypes`. A range that a
configuration dataclass already checks is not checked again here: such an option is read with
:func:`integer` (syntax only) and the dataclass's error becomes the one-line exit 2
(:func:`fail`). Imports nothing of the project.
"""

from cli_common.argtypes import int_at_least, integer, positive_int
from cli_common.parser import USAGE_ERROR, OneLineParser, error_line, fail

__all__ = [
    "USAGE_ERROR",
    "OneLineParser",
    "error_line",
    "fail",
    "int_at_least",
    "integer",
    "positive_int",
]
