"""Landing requirements: what each flight must meet, at what probability (docs/requirements.md).

:class:`Requirements` is an ordered, validated set of :class:`Requirement` (one bound on one
flight quantity at a level; :mod:`sbo.landing.requirement_model`, re-exported here with
:func:`margin` and :func:`violated`): :meth:`Requirements.default` (values and public sources:
:mod:`sbo.landing.requirement_defaults`), or a ``[requirements]`` TOML table over it
(:meth:`Requirements.from_mapping`, :meth:`Requirements.from_toml`). Every configuration error is
one :class:`sbo.config.ConfigError` line naming the field. :mod:`sbo.landing.verdict` turns the
margins of N flights into a verdict.
"""

from __future__ import annotations

import tomllib
from collections.abc import Iterator, Mapping
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

from sbo.config import ConfigError
from sbo.landing.requirement_defaults import default_requirements
from sbo.landing.requirement_model import (
    KEYS,
    LEVEL_3SIGMA,
    QUANTITIES,
    SENSES,
    Quantity,
    Requirement,
    flight_columns,
    margin,
    violated,
)

__all__ = [
    "LEVEL_3SIGMA",
    "QUANTITIES",
    "SENSES",
    "Quantity",
    "Requirement",
    "Requirements",
    "flight_columns",
    "margin",
    "violated",
]


@dataclass(frozen=True)
class Requirements:
    """An ordered set of requirements with unique names (iterate it, or index it by name)."""

    items: tuple[Requirement, ...]

    def __post_init__(self) -> None:
        object.__setattr__(self, "items", tuple(self.items))
        seen: set[str] = set()
        for r in self.items:
            if not isinstance(r, Requirement):
                raise ConfigError(f"requirements: {r!r} is not a Requirement")
            if r.name in seen:
                raise ConfigError(f"requirements.{r.name} is given twice")
            seen.add(r.name)

    def __iter__(self) -> Iterator[Requirement]:
        return iter(self.items)

    def __len__(self) -> int:
        return len(self.items)

    def __getitem__(self, name: str) -> Requirement:
        for r in self.items:
            if r.name == name:
                return r
        raise KeyError(name)

    @property
    def names(self) -> tuple[str, ...]:
        return tuple(r.name for r in self.items)

    @classmethod
    def default(cls, runway: Any = None) -> Requirements:
        """The default requirements on ``runway`` (a :class:`twin.Runway`; default the orbiter's).

        Values, levels and sources: :mod:`sbo.landing.requirement_defaults`, docs/requirements.md.
        """
        return cls(default_requirements(runway))

    @classmethod
    def from_mapping(
        cls, table: Mapping[str, Any], base: Requirements | None = None
    ) -> Requirements:
        """A ``[requirements]`` table over ``base`` (default :meth:`default`).

        Each key is a requirement name and its value a sub-table of :class:`Requirement` fields.
        A name of ``base`` is overridden field by field (a ``limit`` given alone replaces a
        per-weight table, and a ``per_weight`` given alone replaces a limit); a new name adds a
        requirement (``quantity``, ``sense`` and its bounds required; ``level`` default 3 sigma).
        Every error is one :class:`ConfigError` line naming the field.
        """
        base = cls.default() if base is None else base
        if not isinstance(table, Mapping):
            raise ConfigError(f"requirements must be a table, got {table!r}")
        items = {r.name: r for r in base}
        for name, sub in table.items():
            if not isinstance(sub, Mapping):
                raise ConfigError(f"requirements.{name} must be a table, got {sub!r}")
            unknown = sorted(set(sub) - set(KEYS))
            if unknown:
                raise ConfigError(
                    f"unknown key(s) {', '.join(f'requirements.{name}.{k}' for k in unknown)}; "
                    f"known: {', '.join(KEYS)}"
                )
            items[name] = _merged(name, items.get(name), dict(sub))
        return cls(tuple(items.values()))

    @classmethod
    def from_toml(cls, path: str | Path, base: Requirements | None = None) -> Requirements:
        """The ``[requirements]`` table of a TOML file over ``base`` (none: ``base`` itself)."""
        try:
            data = tomllib.loads(Path(path).read_text())
        except (OSError, UnicodeDecodeError, tomllib.TOMLDecodeError) as exc:
            raise ConfigError(f"requirements file {path}: {exc}".splitlines()[0]) from None
        return cls.from_mapping(data.get("requirements", {}), base)

    def to_dict(self) -> dict[str, dict[str, Any]]:
        """The ``[requirements]`` table (:meth:`from_mapping` of it gives the same set)."""
        return {r.name: r.to_dict() for r in self.items}


def _merged(name: str, old: Requirement | None, sub: dict[str, Any]) -> Requirement:
    """``old`` overridden by ``sub`` (or a new requirement from ``sub``)."""
    if old is not None:
        if "limit" in sub and "per_weight" not in sub:
            sub["per_weight"] = ()
        if "per_weight" in sub and "limit" not in sub:
            sub["limit"] = None
        if "sense" in sub and sub["sense"] != old.sense:
            for k in ("limit", "lower", "upper"):
                sub.setdefault(k, None)
    if "per_weight" in sub and isinstance(sub["per_weight"], list):
        sub["per_weight"] = tuple(tuple(p) if isinstance(p, list) else p for p in sub["per_weight"])
    for key in ("quantity", "sense"):
        if old is None and key not in sub:
            raise ConfigError(f"requirements.{name}.{key} must be set for a new requirement")
    try:
        return Requirement(name=name, **sub) if old is None else replace(old, **sub)
    except TypeError as exc:
        raise ConfigError(f"requirements.{name}: {exc}") from None
