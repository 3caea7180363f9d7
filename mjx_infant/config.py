"""Typed configuration: YAML files validated into frozen dataclasses.

Every section is a frozen dataclass whose fields carry their bounds in `metadata`, so one
generic validator gives every key the same clear error: the dotted key, the file, and why.
Static things (sizes, names, switches) and sweepable numbers live side by side here; the
modules that consume them decide which become array leaves.
"""
from __future__ import annotations

import dataclasses
import json
import math
import typing
from pathlib import Path
from typing import Any

import yaml

from mjx_infant.errors import ConfigError


def param(default, *, lo=None, hi=None, lo_open=False, choices=None, doc=""):
    """A dataclass field with bounds: `lo`/`hi` inclusive unless `lo_open` (then `lo < x`). A float
    is always finite: no key gives inf or nan a meaning."""
    meta = {"lo": lo, "hi": hi, "lo_open": lo_open, "choices": choices, "doc": doc}
    if isinstance(default, (list, dict, tuple)):
        frozen = tuple(default) if isinstance(default, list) else default
        return dataclasses.field(default_factory=lambda: frozen, metadata=meta)
    return dataclasses.field(default=default, metadata=meta)


def _where(key: str, source: str | None) -> str:
    return f"'{key}'" + (f" in {source}" if source else "")


def _check_scalar(value, typ, key, source, meta):
    if typ is bool:
        if not isinstance(value, bool):
            raise ConfigError(f"{_where(key, source)}: expected true/false, got {value!r}")
        return value
    if typ is int:
        if isinstance(value, bool) or not isinstance(value, int):
            raise ConfigError(f"{_where(key, source)}: expected an integer, got {value!r}")
    elif typ is float:
        if isinstance(value, str):  # PyYAML reads `1.0e4` (no exponent sign) as a string
            try:
                value = float(value)
            except ValueError:
                pass
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise ConfigError(f"{_where(key, source)}: expected a number, got {value!r}")
        try:
            value = float(value)
        except OverflowError:  # an integer beyond float range
            raise ConfigError(f"{_where(key, source)}: {str(value)[:20]}... is too large for a float") from None
        # NaN passes every bound below (each comparison with it is false), so it is refused here.
        if not math.isfinite(value):
            raise ConfigError(f"{_where(key, source)}: expected a finite number, got {value!r}")
    elif typ is str:
        if not isinstance(value, str):
            raise ConfigError(f"{_where(key, source)}: expected a string, got {value!r}")
    lo, hi, choices = meta.get("lo"), meta.get("hi"), meta.get("choices")
    if choices is not None and value not in choices:
        raise ConfigError(f"{_where(key, source)}: {value!r} is not one of {list(choices)}")
    if lo is not None and (value <= lo if meta.get("lo_open") else value < lo):
        op = ">" if meta.get("lo_open") else ">="
        raise ConfigError(f"{_where(key, source)}: {value!r} must be {op} {lo}")
    if hi is not None and value > hi:
        raise ConfigError(f"{_where(key, source)}: {value!r} must be <= {hi}")
    return value


def _convert(value, typ, key, source, meta):
    if dataclasses.is_dataclass(typ):
        return from_dict(typ, value, source=source, prefix=key)
    origin = typing.get_origin(typ)
    if origin is tuple:
        if not isinstance(value, (list, tuple)):
            raise ConfigError(f"{_where(key, source)}: expected a list, got {value!r}")
        args = typing.get_args(typ)
        if len(args) == 2 and args[1] is Ellipsis:
            args = (args[0],) * len(value)
        if len(args) != len(value):
            raise ConfigError(f"{_where(key, source)}: expected {len(args)} items, got {len(value)}")
        return tuple(_convert(v, a, f"{key}[{i}]", source, meta) for i, (v, a) in enumerate(zip(value, args)))
    if origin is dict:
        if not isinstance(value, dict):
            raise ConfigError(f"{_where(key, source)}: expected a mapping, got {value!r}")
        _, vt = typing.get_args(typ)
        return {str(k): _convert(v, vt, f"{key}.{k}", source, meta) for k, v in value.items()}
    return _check_scalar(value, typ, key, source, meta)


def from_dict(cls, data: dict | None, *, source: str | None = None, prefix: str = ""):
    """Builds dataclass `cls` from a mapping; unknown keys and bad values raise ConfigError."""
    data = {} if data is None else data
    if not isinstance(data, dict):
        raise ConfigError(f"{_where(prefix or '<root>', source)}: expected a mapping, got {data!r}")
    for old, new in getattr(cls, "RENAMED", {}).items():  # so files written under an old name still load
        if old in data:
            if new in data:
                raise ConfigError(f"{_where(f'{prefix}.{old}' if prefix else old, source)}: the old name of "
                                  f"'{new}', which is given too; keep one of them")
            data = {(new if k == old else k): v for k, v in data.items()}
    hints = typing.get_type_hints(cls)
    fields = {f.name: f for f in dataclasses.fields(cls)}
    unknown = sorted(set(data) - set(fields), key=str)  # YAML keys may be numbers, dates, None...
    if unknown:
        name = f"{prefix}.{unknown[0]}" if prefix else unknown[0]
        raise ConfigError(f"{_where(name, source)}: unknown key; valid keys here: {sorted(fields)}")
    kwargs = {}
    for name, f in fields.items():
        key = f"{prefix}.{name}" if prefix else name
        if name in data:
            value = data[name]
            default = f.default if f.default is not dataclasses.MISSING else None
            if dataclasses.is_dataclass(hints[name]) and isinstance(value, dict) and default is not None:
                # A partial mapping overrides the section's own defaults, not the class's.
                value = _merge(to_dict(default), value)
            kwargs[name] = _convert(value, hints[name], key, source, f.metadata)
    obj = cls(**kwargs)
    check = getattr(obj, "check", None)
    if check is not None:
        try:
            check()
        except ConfigError as e:
            raise ConfigError(f"{_where(prefix or '<root>', source)}: {e}") from None
    return obj


def _merge(base: dict, update: dict) -> dict:
    out = dict(base)
    for k, v in update.items():
        out[k] = _merge(out[k], v) if isinstance(v, dict) and isinstance(out.get(k), dict) else v
    return out


def to_dict(obj) -> Any:
    """The plain-data (YAML/JSON-ready) form of a config dataclass."""
    if dataclasses.is_dataclass(obj):
        return {f.name: to_dict(getattr(obj, f.name)) for f in dataclasses.fields(obj)}
    if isinstance(obj, tuple):
        return [to_dict(v) for v in obj]
    if isinstance(obj, dict):
        return {k: to_dict(v) for k, v in obj.items()}
    return obj


def apply_overrides(data: dict, overrides: list[str]) -> dict:
    """Applies `a.b.c=value` strings (values parsed as YAML) to a nested mapping, in place."""
    for item in overrides:
        if "=" not in item:
            raise ConfigError(f"override {item!r}: expected key=value")
        key, raw = item.split("=", 1)
        node = data
        parts = key.strip().split(".")
        for p in parts[:-1]:
            node = node.setdefault(p, {})
            if not isinstance(node, dict):
                raise ConfigError(f"override {item!r}: '{p}' is not a section")
        try:
            node[parts[-1]] = yaml.safe_load(raw)
        except (yaml.YAMLError, ValueError) as e:  # PyYAML raises ValueError for impossible dates
            raise ConfigError(f"override {item!r}: the value is not valid YAML: {_one_line(e)}") from None
    return data


def _one_line(e: Exception) -> str:
    return " ".join(str(e).split())


def read_file(path: str | Path, what: str, fmt: str) -> Any:
    """Parses a YAML or JSON file; a missing or malformed file is a ConfigError naming it."""
    path = Path(path)
    if not path.is_file():
        raise ConfigError(f"{what} {path} does not exist")
    parse, error = {"YAML": (yaml.safe_load, yaml.YAMLError), "JSON": (json.loads, json.JSONDecodeError)}[fmt]
    try:
        return parse(path.read_text())
    # ValueError: text that is not UTF-8, or a date PyYAML cannot build; RecursionError: absurd nesting
    except (error, ValueError, RecursionError) as e:
        raise ConfigError(f"{path}: not valid {fmt}: {_one_line(e)}") from None


def read_yaml(path: str | Path) -> dict:
    data = read_file(path, "config file", "YAML")
    if data is None:  # an empty file would run every default, a long job the user did not ask for
        raise ConfigError(f"config file {path} is empty: name at least one section, or give no config file "
                          "to run on the defaults")
    if not isinstance(data, dict):
        raise ConfigError(f"{path}: a config file is a mapping of sections, got {type(data).__name__}")
    return data


def load(cls, path: str | Path | None = None, overrides: list[str] = ()):
    """Loads `cls` from a YAML file (or defaults when None) plus `--set` overrides."""
    data = read_yaml(path) if path is not None else {}
    apply_overrides(data, list(overrides))
    source = str(path) if path is not None else None
    if overrides:
        source = f"{source or 'defaults'} (with --set {' '.join(overrides)})"
    return from_dict(cls, data, source=source)


def replace(obj, **changes):
    return dataclasses.replace(obj, **changes)


__all__ = ["ConfigError", "param", "from_dict", "to_dict", "load", "read_yaml", "apply_overrides", "replace"]
