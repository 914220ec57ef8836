"""Aircraft data: JSBSim models written for this project.

This package holds data only. Code finds it through :func:`root` (a JSBSim root directory whose
``aircraft/<name>/<name>.xml`` files are the models) and :func:`model_path`.
"""

from __future__ import annotations

from pathlib import Path

__all__ = ["root", "model_path", "DEFAULT_MODEL"]

DEFAULT_MODEL = "hv"


def root() -> Path:
    """JSBSim root directory: its ``aircraft/`` sub-folder is this package's parent folder."""
    return Path(__file__).resolve().parent.parent


def model_path(name: str = DEFAULT_MODEL) -> Path:
    """Path of the model XML ``aircraft/<name>/<name>.xml``."""
    path = Path(__file__).resolve().parent / name / f"{name}.xml"
    if not path.is_file():
        raise FileNotFoundError(f"no JSBSim model '{name}' at {path}")
    return path
