"""Reading a YAML file a user wrote, field by field, with one-line errors that name the file and the field.

World files, vehicle profiles and the other YAML a user hands the stack are
read through :class:`FieldReader`: each error is an exception of the
caller's class whose message reads ``FILE: FIELD: what is wrong``.
"""

from __future__ import annotations

import math
from importlib import resources
from pathlib import Path
from typing import Any, NoReturn

import yaml


def parse_yaml(text: str, source: str, error: type[Exception]) -> Any:
    """The YAML document in ``text``; a syntax error raises ``error`` with line and column."""
    try:
        return yaml.safe_load(text)
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        where = f" at line {mark.line + 1}, column {mark.column + 1}" if mark else ""
        problem = getattr(exc, "problem", None) or str(exc).splitlines()[0]
        raise error(f"{source}: YAML syntax error{where}: {problem}") from None


def _label(where: str, key: str) -> str:
    return f"{where}.{key}" if where else key


class FieldReader:
    """Checks the fields of a parsed YAML document; every failure raises ``error``."""

    def __init__(self, source: str, error: type[Exception]) -> None:
        self.source, self.error = source, error

    def fail(self, where: str, message: str) -> NoReturn:
        raise self.error(f"{self.source}: {where}: {message}")

    def mapping(self, value: Any, where: str) -> dict:
        if not isinstance(value, dict):
            self.fail(where, f"must be a mapping, got {type(value).__name__}")
        return value

    def section(self, parent: dict, key: str, where: str = "") -> dict:
        """A required sub-mapping."""
        if key not in parent:
            self.fail(_label(where, key), "missing")
        return self.mapping(parent[key], _label(where, key))

    def _required(self, parent: dict, key: str, where: str):
        if key not in parent:
            self.fail(_label(where, key), "missing")
        return parent[key]

    def number(self, parent: dict, key: str, where: str = "", default: float | None = None, positive: bool = False,
               low: float | None = None, high: float | None = None) -> float:
        label = _label(where, key)
        if key not in parent and default is not None:
            return default
        value = self._required(parent, key, where)
        if isinstance(value, bool) or not isinstance(value, int | float) or not math.isfinite(value):
            self.fail(label, f"must be a number, got {value!r}")
        if positive and value <= 0:
            self.fail(label, f"must be positive, got {value!r}")
        if (low is not None and value < low) or (high is not None and value > high):
            self.fail(label, f"must be from {low:g} to {high:g}, got {value!r}" if low is not None and high is not None
                      else f"must be at least {low:g}, got {value!r}" if low is not None
                      else f"must be at most {high:g}, got {value!r}")
        return float(value)

    def string(self, parent: dict, key: str, where: str = "", default: str | None = None) -> str:
        label = _label(where, key)
        if key not in parent and default is not None:
            return default
        value = self._required(parent, key, where)
        if not isinstance(value, str) or not value:
            self.fail(label, f"must be a non-empty string, got {value!r}")
        return value

    def choice(self, parent: dict, key: str, choices: tuple[str, ...], where: str = "") -> str:
        value = self.string(parent, key, where)
        if value not in choices:
            self.fail(_label(where, key), f"unknown {value!r} (expected one of {', '.join(choices)})")
        return value

    def names(self, parent: dict, key: str, choices: tuple[str, ...], where: str = "") -> tuple[str, ...]:
        """A list of names, each one of ``choices``, none twice (an empty list if absent)."""
        label = _label(where, key)
        value = parent.get(key, []) or []
        if not isinstance(value, list) or not all(isinstance(v, str) for v in value):
            self.fail(label, f"must be a list of names, got {value!r}")
        for v in value:
            if v not in choices:
                self.fail(label, f"unknown {v!r} (expected some of {', '.join(choices)})")
        if len(set(value)) != len(value):
            self.fail(label, "names one twice")
        return tuple(value)

    def point(self, value: Any, where: str) -> tuple[float, float]:
        if not isinstance(value, list | tuple) or len(value) != 2:
            self.fail(where, f"must be a point [x, y], got {value!r}")
        for i, v in enumerate(value):
            if isinstance(v, bool) or not isinstance(v, int | float) or not math.isfinite(v):
                self.fail(f"{where}[{i}]", f"must be a number, got {v!r}")
        return float(value[0]), float(value[1])

    def only(self, item: dict, allowed: set[str], where: str) -> None:
        unknown = sorted(set(item) - allowed, key=str)
        if unknown:
            self.fail(where, f"unknown field(s) {', '.join(map(str, unknown))} (allowed: {', '.join(sorted(allowed))})")


def shipped_names(package: str, folder: str) -> list[str]:
    """The YAML files a package ships in ``folder``, by name."""
    return sorted(p.name.removesuffix(".yaml") for p in (resources.files(package) / folder).iterdir()
                  if p.name.endswith(".yaml"))


def resolve_shipped(name_or_path: str, package: str, folder: str, what: str, error: type[Exception]) -> Path:
    """A YAML file by path, or by the name of one the package ships; ``error`` names the shipped ones."""
    candidate = Path(name_or_path)
    if candidate.suffix in (".yaml", ".yml") or candidate.is_file():
        return candidate
    shipped = Path(str(resources.files(package) / folder / f"{name_or_path}.yaml"))
    if shipped.exists():
        return shipped
    raise error(f"no {what} named {name_or_path!r}; shipped {what}s: {', '.join(shipped_names(package, folder))} "
                "(or give a path)")
