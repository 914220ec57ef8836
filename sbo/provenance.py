"""Provenance of a result file: the Python and the versions of the packages that computed it.

A figure moves with the numerical stack as well as with the code (a GP fit with another
gpytorch, a network trained with another torch), so every result file records them beside the
commit and the simulation version.
"""

from __future__ import annotations

import platform
from collections.abc import Iterable
from importlib import metadata
from typing import Any

__all__ = ["PACKAGES", "environment", "package_versions"]

#: The packages whose versions a result records (None in the record: not installed).
PACKAGES: tuple[str, ...] = (
    "numpy",
    "scipy",
    "torch",
    "optuna",
    "botorch",
    "gpytorch",
    "HEBO",
    "cmaes",
    "dask",
    "distributed",
    "casadi",
    "jsbsim",
    "matplotlib",
)


def package_versions(names: Iterable[str] = PACKAGES) -> dict[str, str | None]:
    """``{name: installed version or None}`` for each distribution name."""
    out: dict[str, str | None] = {}
    for name in names:
        try:
            out[name] = metadata.version(name)
        except metadata.PackageNotFoundError:
            out[name] = None
    return out


def environment() -> dict[str, Any]:
    """``{"python", "platform", "packages", "kernels"}`` of this process (JSON-ready).

    ``kernels`` is :func:`sbo.numerics.kernel_state`: the torch vector ISA and MKL branch.
    """
    from sbo.numerics import kernel_state

    return {
        "python": platform.python_version(),
        "platform": platform.platform(),
        "packages": package_versions(),
        "kernels": kernel_state(),
    }
