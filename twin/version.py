"""Version of the simulation: a hash of the code and data behind a flight."""

from __future__ import annotations

import hashlib
from functools import lru_cache
from pathlib import Path

import aircraft

__all__ = ["simulation_version"]

_ROOT = Path(__file__).resolve().parent.parent


@lru_cache(maxsize=1)
def simulation_version() -> str:
    """SHA-256 (16 hex digits) of the code and data behind a landing evaluation.

    Covers every ``.py`` file of the ``alip`` and ``twin`` packages (subpackages included) and
    every ``.xml`` file of the shipped vehicle models, in a fixed order, so a store written by
    other ALIP or twin code, or another vehicle model, is recognised.
    """
    digest = hashlib.sha256()
    roots = [(_ROOT / "alip", "**/*.py"), (_ROOT / "twin", "**/*.py")]
    roots.append((Path(aircraft.__file__).parent, "*/*.xml"))
    for root, pattern in roots:
        for path in sorted(root.glob(pattern)):
            digest.update(path.relative_to(root.parent).as_posix().encode())
            digest.update(path.read_bytes())
    return digest.hexdigest()[:16]


def source_state() -> dict[str, object]:
    """Provenance of a published figure: the git commit of the checkout the code runs from,
    whether its tree is clean, and :func:`simulation_version`.

    ``commit`` is ``""`` and ``clean`` is None outside a git checkout (an installed package).
    """
    import subprocess

    def git(*args: str) -> str | None:
        try:
            out = subprocess.run(
                ["git", *args], cwd=_ROOT, capture_output=True, text=True, timeout=10
            )
        except (OSError, subprocess.SubprocessError):
            return None
        return out.stdout.strip() if out.returncode == 0 else None

    commit = git("rev-parse", "HEAD")
    status = git("status", "--porcelain", "--untracked-files=no") if commit else None
    return {
        "commit": commit or "",
        "clean": None if status is None else status == "",
        "simulation_version": simulation_version(),
    }
