"""Module attributes resolved on first use (PEP 562), for names re-exported from a module that
itself imports the exporting module (an eager import would be circular)."""

from __future__ import annotations

import importlib
from collections.abc import Callable, Mapping
from typing import Any

__all__ = ["lazy_exports"]


def lazy_exports(
    namespace: dict[str, Any], exports: Mapping[str, str]
) -> tuple[Callable[[str], Any], Callable[[], list[str]]]:
    """Module ``__getattr__`` and ``__dir__`` that import ``exports`` on first use.

    Parameters
    ----------
    namespace : dict
        The exporting module's ``globals()``.
    exports : mapping name -> module
        Each name and the module it is defined in.

    Returns
    -------
    tuple of callable
        ``(__getattr__, __dir__)``, to assign in the exporting module.
    """
    name_of_module = namespace["__name__"]

    def __getattr__(name: str) -> Any:
        module = exports.get(name)
        if module is None:
            raise AttributeError(f"module {name_of_module!r} has no attribute {name!r}")
        return getattr(importlib.import_module(module), name)

    def __dir__() -> list[str]:
        return sorted(set(namespace) | set(exports))

    return __getattr__, __dir__
