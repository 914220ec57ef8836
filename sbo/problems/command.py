"""An external program as a :class:`~sbo.problems.protocol.Problem`: :class:`CommandProblem`.

The program reads the inputs as a JSON object (stdin or a temporary file) and prints its outputs
as JSON; what it may print, and how failures become outcomes, is described in :mod:`sbo.problems`.
It runs in its own process group, so a timeout kills it and everything it started.
"""

from __future__ import annotations

import contextlib
import json
import math
import os
import shlex
import signal
import subprocess
import sys
import tempfile
import time
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from sbo.problems.protocol import Outcome, statuses_of
from sbo.problems.spec import ProblemSpecError, Space, is_sequence, to_outcome

__all__ = ["CommandProblem"]

_STDERR_TAIL = 1500


def _argv(command: str | Sequence[str]) -> list[str]:
    if isinstance(command, str):
        try:
            argv = shlex.split(command)
        except ValueError as exc:
            raise ProblemSpecError(f"cannot parse command {command!r}: {exc}") from exc
    elif is_sequence(command):
        argv = [str(a) for a in command]
    else:
        raise ProblemSpecError(f"command must be a string or a list of arguments, got {command!r}")
    if not argv or not argv[0]:
        raise ProblemSpecError("the command is empty")
    return argv


def _tail(text: str) -> str:
    text = text.strip()
    return text if len(text) <= _STDERR_TAIL else "..." + text[-_STDERR_TAIL:]


def _child_setup() -> None:  # pragma: no cover - runs in the forked child
    os.setpgrp()  # own group: a timeout kills the command and everything it started
    if sys.platform.startswith("linux"):
        with contextlib.suppress(Exception):
            import ctypes

            ctypes.CDLL(None).prctl(1, signal.SIGKILL, 0, 0, 0)  # die with the worker


def _parse_json_output(stdout: str) -> Any:
    text = stdout.strip()
    try:
        return json.loads(text)
    except ValueError:
        lines = [ln for ln in text.splitlines() if ln.strip()]
        if not lines:
            raise
        return json.loads(lines[-1])  # allow log lines before the final JSON line


class CommandProblem(Space):
    """An external program as a Problem.

    The inputs are sent as a JSON object ``{"name": value, ...}``: on stdin
    (``input_mode="stdin"``), or in a temporary file whose path replaces ``{input}`` in the
    arguments (appended when there is no ``{input}``; ``input_mode="file"``). The program prints
    its outputs as JSON on stdout (the whole of stdout, or its last line).

    Parameters
    ----------
    command : str or sequence of str
        Command line (``shlex``-split when a string; no shell).
    inputs, input_names, bounds, outputs, output_names, nominal, problem_id, failure_statuses
        As for :class:`~sbo.problems.callable.CallableProblem`.
    input_mode : {"stdin", "file"}
    timeout_s : float, optional
        Kill the command (and its process group) after this long -> ``"timeout"``.
    cwd : str, optional
        Working directory of the command.
    env : mapping, optional
        Extra environment variables.
    """

    def __init__(
        self,
        command: str | Sequence[str],
        *,
        inputs: Mapping[str, Sequence[float]] | None = None,
        input_names: Sequence[str] | None = None,
        bounds: Any = None,
        outputs: Sequence[str] | None = None,
        output_names: Sequence[str] | None = None,
        nominal: Any = None,
        problem_id: str | None = None,
        failure_statuses: Sequence[str] | None = None,
        input_mode: str = "stdin",
        timeout_s: float | None = None,
        cwd: str | None = None,
        env: Mapping[str, str] | None = None,
    ) -> None:
        self._init_space(
            inputs, input_names, bounds, outputs, output_names, nominal, failure_statuses
        )
        self.argv = _argv(command)
        if input_mode not in ("stdin", "file"):
            raise ProblemSpecError(f"input_mode must be 'stdin' or 'file', got {input_mode!r}")
        self.input_mode = input_mode
        if timeout_s is not None:
            try:
                timeout_s = float(timeout_s)
            except (TypeError, ValueError):
                timeout_s = math.nan
            if not (math.isfinite(timeout_s) and timeout_s > 0):
                raise ProblemSpecError(f"timeout_s must be a positive number, got {timeout_s!r}")
        self.timeout_s = timeout_s
        if cwd is not None and not os.path.isdir(cwd):
            raise ProblemSpecError(f"cwd {cwd!r} is not a directory")
        self.cwd = cwd
        self.env = {str(k): str(v) for k, v in (env or {}).items()}
        self.problem_id = problem_id or "command:" + shlex.join(self.argv)

    def evaluate(self, x: np.ndarray) -> Outcome:
        """Run the command once; never raises."""
        t0 = time.perf_counter()
        try:
            payload = json.dumps(self._inputs(x), allow_nan=False)
        except ValueError as exc:
            return Outcome.failure("error", f"cannot encode inputs: {exc}")
        tmp = None
        argv = list(self.argv)
        stdin = payload
        try:
            if self.input_mode == "file":
                fd, tmp = tempfile.mkstemp(prefix="sbo-input-", suffix=".json")
                with os.fdopen(fd, "w") as fh:
                    fh.write(payload)
                argv = [a.replace("{input}", tmp) for a in argv]
                if argv == self.argv:
                    argv.append(tmp)
                stdin = ""
            return self._run(argv, stdin, t0)
        finally:
            if tmp is not None:
                with contextlib.suppress(OSError):
                    os.unlink(tmp)

    def _run(self, argv: list[str], stdin: str, t0: float) -> Outcome:
        env = {**os.environ, **self.env} if self.env else None
        try:
            proc = subprocess.Popen(
                argv,
                stdin=subprocess.PIPE,
                stdout=subprocess.PIPE,
                stderr=subprocess.PIPE,
                text=True,
                cwd=self.cwd,
                env=env,
                preexec_fn=_child_setup,
            )
        except OSError as exc:
            return Outcome.failure("error", f"cannot start {argv[0]!r}: {exc}")
        try:
            stdout, stderr = proc.communicate(stdin, timeout=self.timeout_s)
        except subprocess.TimeoutExpired:
            with contextlib.suppress(ProcessLookupError, PermissionError):
                os.killpg(proc.pid, signal.SIGKILL)
            proc.kill()
            _, stderr = proc.communicate()
            return Outcome.failure(
                "timeout",
                f"command timed out after {self.timeout_s:g} s and was killed; stderr: {_tail(stderr)}",
                time.perf_counter() - t0,
            )
        wall = time.perf_counter() - t0
        if proc.returncode != 0:
            how = (
                f"was killed by signal {-proc.returncode}"
                if proc.returncode < 0
                else f"exited with code {proc.returncode}"
            )
            return Outcome.failure("error", f"command {how}; stderr: {_tail(stderr)}", wall)
        try:
            result = _parse_json_output(stdout)
        except ValueError as exc:
            return Outcome.failure(
                "error",
                f"command printed no valid JSON ({exc}); stdout: {_tail(stdout)!r}; "
                f"stderr: {_tail(stderr)}",
                wall,
            )
        return to_outcome(result, self.output_names, wall, statuses_of(self))

    def __repr__(self) -> str:
        return f"CommandProblem({shlex.join(self.argv)!r}, inputs={list(self.input_names)})"
