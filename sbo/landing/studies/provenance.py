"""Where a published number came from: git commit, clean tree, simulation version, command."""

from __future__ import annotations

import datetime
import subprocess
from pathlib import Path
from typing import Any

__all__ = ["git_state", "provenance"]

_ROOT = Path(__file__).resolve().parents[3]


def _git(*args: str) -> str | None:
    try:
        out = subprocess.run(["git", *args], cwd=_ROOT, capture_output=True, text=True, timeout=10)
    except (OSError, subprocess.SubprocessError):
        return None
    return out.stdout.rstrip() if out.returncode == 0 else None


def git_state() -> dict[str, Any]:
    """``{"commit", "clean", "dirty"}`` of the checkout this code runs from.

    ``clean`` ignores untracked files (outputs being written are untracked); ``dirty`` lists the
    modified tracked files. Outside a git checkout: commit ``""``, clean None.
    """
    commit = (_git("rev-parse", "HEAD") or "").strip()
    if not commit:
        return {"commit": "", "clean": None, "dirty": []}
    status = _git("status", "--porcelain", "--untracked-files=no") or ""
    dirty = [line[3:] for line in status.splitlines() if line.strip()]
    return {"commit": commit, "clean": not dirty, "dirty": dirty}


def provenance(problem: Any, command: str) -> dict[str, Any]:
    """Provenance of a study's outputs.

    Parameters
    ----------
    problem : Problem
        The simulation; its ``fingerprint_extra()["simulation_version"]`` (the landing problem's
        hash of the ALIP and twin code and the vehicle models) is recorded when it has one.
    command : str
        The exact command that produced the outputs.
    """
    extra = problem.fingerprint_extra() if hasattr(problem, "fingerprint_extra") else {}
    return {
        **git_state(),
        "simulation_version": extra.get("simulation_version", ""),
        "problem": getattr(problem, "problem_id", type(problem).__name__),
        "command": command,
        "date_utc": datetime.datetime.now(datetime.UTC).strftime("%Y-%m-%dT%H:%M:%SZ"),
    }
