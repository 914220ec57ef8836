"""The argument parser of every command line, and the one-line error it and its callers print."""

from __future__ import annotations

import argparse
import sys
from typing import NoReturn

__all__ = ["USAGE_ERROR", "OneLineParser", "error_line", "fail"]

#: Exit code of bad input (a flag, a file or a value), as argparse's own.
USAGE_ERROR = 2


class OneLineParser(argparse.ArgumentParser):
    """:class:`argparse.ArgumentParser` whose errors are one line, ``PROG: error: MESSAGE``.

    argparse prints the usage text before the message; a command of this project prints only
    the message (naming the option and what it accepts) and exits with :data:`USAGE_ERROR`.
    """

    def error(self, message: str) -> NoReturn:
        self.exit(USAGE_ERROR, f"{self.prog}: error: {error_line(message)}\n")


def error_line(error: BaseException | str) -> str:
    """The first line of an error's message (its type's name if the message is empty)."""
    text = str(error)
    if not text.strip():
        return type(error).__name__ if isinstance(error, BaseException) else "error"
    return text.strip().splitlines()[0]


def fail(prog: str, error: BaseException | str, code: int = USAGE_ERROR) -> int:
    """Print ``PROG: error: <first line of error>`` on stderr and return ``code`` (an exit code).

    Examples
    --------
    >>> import contextlib, io
    >>> err = io.StringIO()
    >>> with contextlib.redirect_stderr(err):
    ...     code = fail("python -m twin", ValueError("--aero: key 'cd' unknown\\nmore"))
    >>> code, err.getvalue()
    (2, "python -m twin: error: --aero: key 'cd' unknown\\n")
    """
    print(f"{prog}: error: {error_line(error)}", file=sys.stderr)
    return code
