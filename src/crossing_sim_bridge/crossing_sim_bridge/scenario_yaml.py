"""Reading a scenario YAML: a key-path-aware section reader that rejects unknown keys, the
``base:`` chain (mappings merged key by key, ``crossings`` by id), number/pair/time parsing.
Every error is a `ScenarioError` naming the offending key path."""
from __future__ import annotations

import copy
import math
from datetime import datetime, UTC
from pathlib import Path
from typing import Any, Callable

import yaml

from .scenario_model import ScenarioError

_REQUIRED = object()


class _Section:
    """One mapping of the YAML with its key path; tracks used keys to reject unknown ones."""

    def __init__(self, data: Any, path: str) -> None:
        if data is None:
            data = {}
        if not isinstance(data, dict):
            raise ScenarioError(f'{path or "scenario"}: expected a mapping, got {type(data).__name__}')
        self._used: set[str] = set()
        self.data, self.path = data, path

    def key(self, name: str) -> str:
        return f'{self.path}.{name}' if self.path else name

    def raw(self, name: str, default: Any = _REQUIRED) -> Any:
        self._used.add(name)
        if name not in self.data or self.data[name] is None:
            if default is _REQUIRED:
                raise ScenarioError(f'{self.key(name)}: required')
            return default
        return self.data[name]

    def number(self, name: str, default: Any = _REQUIRED, check: Callable[[float], bool] | None = None,
               check_text: str = '') -> float:
        v = self.raw(name, default)
        if isinstance(v, bool) or not isinstance(v, (int, float)):
            raise ScenarioError(f'{self.key(name)}: expected a number, got {v!r}')
        if not math.isfinite(v):
            raise ScenarioError(f'{self.key(name)}: {v!r} is invalid, must be a finite number')
        if check is not None and not check(float(v)):
            raise ScenarioError(f'{self.key(name)}: {v!r} is invalid, must be {check_text}')
        return float(v)

    def integer(self, name: str, default: Any = _REQUIRED, minimum: int | None = None) -> int:
        v = self.raw(name, default)
        if isinstance(v, bool) or not isinstance(v, int):
            raise ScenarioError(f'{self.key(name)}: expected an integer, got {v!r}')
        if minimum is not None and v < minimum:
            raise ScenarioError(f'{self.key(name)}: {v} is invalid, must be >= {minimum}')
        return v

    def text(self, name: str, default: Any = _REQUIRED, choices: tuple[str, ...] | None = None) -> str:
        v = self.raw(name, default)
        if not isinstance(v, str):
            raise ScenarioError(f'{self.key(name)}: expected text, got {v!r}')
        if choices is not None and v not in choices:
            raise ScenarioError(f'{self.key(name)}: {v!r} is not one of {list(choices)}')
        return v

    def flag(self, name: str, default: Any = _REQUIRED) -> bool:
        v = self.raw(name, default)
        if not isinstance(v, bool):
            raise ScenarioError(f'{self.key(name)}: expected true/false, got {v!r}')
        return v

    def items(self, name: str, default: Any = _REQUIRED) -> list:
        v = self.raw(name, default)
        if not isinstance(v, list):
            raise ScenarioError(f'{self.key(name)}: expected a list, got {v!r}')
        return v

    def section(self, name: str) -> _Section:
        return _Section(self.raw(name, {}), self.key(name))

    def done(self) -> None:
        unknown = sorted(set(self.data) - self._used)
        if unknown:
            raise ScenarioError(f'{self.path or "scenario"}: unknown key(s) {unknown}')


def _positive(v: float) -> bool:
    return v > 0


def _non_negative(v: float) -> bool:
    return v >= 0


def _pair_list(values: list, key: str, n: int = 2) -> list[tuple[float, ...]]:
    out = []
    for i, item in enumerate(values):
        if (not isinstance(item, (list, tuple)) or len(item) != n
                or not all(isinstance(x, (int, float)) and not isinstance(x, bool) and math.isfinite(x)
                           for x in item)):
            raise ScenarioError(f'{key}[{i}]: expected [{", ".join(["number"] * n)}] (finite), got {item!r}')
        out.append(tuple(float(x) for x in item))
    return out


def _merge(base: Any, over: Any) -> Any:
    """Deep merge: mappings key by key, `crossings` lists by id, everything else replaced."""
    if isinstance(base, dict) and isinstance(over, dict):
        out = dict(base)
        for k, v in over.items():
            if k == 'crossings' and isinstance(base.get(k), list) and isinstance(v, list):
                merged = [copy.deepcopy(c) for c in base[k]]
                index = {c.get('id'): i for i, c in enumerate(merged) if isinstance(c, dict)}
                for c in v:
                    if isinstance(c, dict) and c.get('id') in index:
                        merged[index[c['id']]] = _merge(merged[index[c['id']]], c)
                    else:
                        merged.append(c)
                out[k] = merged
            else:
                out[k] = _merge(base.get(k), v) if k in base else v
        return out
    return copy.deepcopy(over)


def _read_yaml(path: Path, seen: tuple[Path, ...] = ()) -> dict:
    path = path.resolve()
    if path in seen:
        raise ScenarioError(f'{path}: "base" chain loops back to itself')
    try:
        data = yaml.safe_load(path.read_text(encoding='utf-8'))
    except OSError as exc:
        raise FileNotFoundError(f'cannot read scenario {path}: {exc.strerror}') from None
    except yaml.YAMLError as exc:              # one line: where and what, not the multi-line excerpt
        mark = getattr(exc, 'problem_mark', None)
        where = f' at line {mark.line + 1}, column {mark.column + 1}' if mark is not None else ''
        problem = getattr(exc, 'problem', None) or ' '.join(str(exc).split())
        raise ScenarioError(f'{path}: not valid YAML{where}: {problem}') from None
    if not isinstance(data, dict):
        raise ScenarioError(f'{path}: a scenario must be a YAML mapping')
    base = data.pop('base', None)
    if base is None:
        return data
    if not isinstance(base, str):
        raise ScenarioError(f'{path}: base: expected a file name, got {base!r}')
    try:
        parent = _read_yaml(path.parent / base, seen + (path,))
    except FileNotFoundError as exc:
        raise ScenarioError(f'{path}: base: {exc}') from None
    return _merge(parent, data)


def _start_time_ns(value: Any, key: str) -> int:
    if isinstance(value, datetime):
        dt = value
    elif isinstance(value, str):
        try:
            dt = datetime.fromisoformat(value.replace('Z', '+00:00'))
        except ValueError:
            raise ScenarioError(f'{key}: {value!r} is not an ISO 8601 time such as 2026-03-01T10:00:00Z') from None
    else:
        raise ScenarioError(f'{key}: expected an ISO 8601 time, got {value!r}')
    if dt.tzinfo is None:
        dt = dt.replace(tzinfo=UTC)
    return int(round(dt.timestamp() * 1e6)) * 1000
