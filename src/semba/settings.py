"""Typed, nested configs built from mappings, merged in layers, with where each value came from.

Every config in semba is a dataclass; a config may contain others (an attack config
holds a train, a poison, an MSSA and a synth config). This module is the one place
that turns mappings (YAML files, presets, command-line `--set KEY=VALUE`) into those
dataclasses:

* `from_mapping(cls, data)` builds and validates a dataclass, recursing into nested
  ones and naming any unknown key by its dotted path;
* `to_mapping(cfg)` is its inverse (plain JSON/YAML types);
* `merge_layers(layers)` deep-merges mappings in order (later wins) and records, for
  every leaf, which layer set it: the precedence of `semba attack` and
  `semba config show` is default < preset < config file < command line;
* `load_preset(name)` reads a preset shipped in the package (`semba/presets/*.yaml`);
* `add_options(parser, cls)` derives command-line options, defaults and choices from
  the dataclass fields, so the CLI never repeats them.
"""

from __future__ import annotations

import argparse
import dataclasses
import types
import typing
from dataclasses import MISSING, fields, is_dataclass
from importlib import resources
from pathlib import Path
from typing import Any

import yaml


class ConfigError(ValueError):
    """An option has a value semba cannot use; the message names the option. (Here, below
    semba.config, so that the config machinery and the conventions import one way.)"""


PRESET_PACKAGE = "semba"
PRESET_FOLDER = "presets"


# -- building dataclasses from mappings ----------------------------------------------------
def _hints(cls: type) -> dict[str, Any]:
    return typing.get_type_hints(cls)


def _dataclass_of(tp) -> type | None:
    """The dataclass a field holds (also through `X | None`), else None."""
    if is_dataclass(tp):
        return tp
    if typing.get_origin(tp) in (typing.Union, types.UnionType):
        for a in typing.get_args(tp):
            if is_dataclass(a):
                return a
    return None


def _default_of(f: dataclasses.Field):
    if f.default is not MISSING:
        return f.default
    if f.default_factory is not MISSING:
        return f.default_factory()
    return MISSING


def from_mapping(cls: type, data: dict | None, where: str = ""):
    """Build `cls` from a mapping; unknown keys fail with their dotted path."""
    data = {} if data is None else data
    if not isinstance(data, dict):
        raise ConfigError(f"{where or cls.__name__}: expected a mapping of options, got {data!r}")
    hints = _hints(cls)
    known = {f.name: f for f in fields(cls) if f.init}
    unknown = sorted(set(data) - set(known))
    if unknown:
        path = ", ".join(f"{where}.{k}" if where else k for k in unknown)
        raise ConfigError(f"unknown option(s) {path}; known{' under ' + where if where else ''}: {sorted(known)}")
    kw: dict[str, Any] = {}
    for name, f in known.items():
        if name not in data:
            continue
        v = data[name]
        sub = _dataclass_of(hints[name])
        key = f"{where}.{name}" if where else name
        if sub is not None and isinstance(v, dict):
            base = _default_of(f)
            start = to_mapping(base) if is_dataclass(base) else {}
            v = from_mapping(sub, deep_merge(start, v), key)
        elif isinstance(v, list):
            v = tuple(tuple(x) if isinstance(x, list) else x for x in v)
        if not _type_ok(v, hints[name]):
            what = f"a mapping of {sub.__name__} options" if sub is not None else _type_name(hints[name])
            raise ConfigError(f"{key} must be {what}, got {v!r} ({type(v).__name__})")
        kw[name] = v
    try:
        return cls(**kw)
    except TypeError as e:
        raise ConfigError(f"{where or cls.__name__}: {e}") from None


def to_mapping(cfg) -> Any:
    """A dataclass (nested) as plain dicts, lists and scalars."""
    if is_dataclass(cfg) and not isinstance(cfg, type):
        return {f.name: to_mapping(getattr(cfg, f.name)) for f in fields(cfg) if f.init}
    if isinstance(cfg, dict):
        return {k: to_mapping(v) for k, v in cfg.items()}
    if isinstance(cfg, (list, tuple)):
        return [to_mapping(v) for v in cfg]
    return cfg


def _type_ok(v, tp) -> bool:
    """Whether a value read from YAML fits a field's annotation. Booleans are not numbers
    (`batch_size: true` is a mistake, not 1), a string is not a number (`rate: '0.5'`);
    an int is a float. Annotations this cannot judge (Any, dicts of anything) accept."""
    origin = typing.get_origin(tp)
    if tp is Any or tp is object:
        return True
    if origin in (typing.Union, types.UnionType):
        return any(_type_ok(v, a) for a in typing.get_args(tp))
    if tp is type(None):
        return v is None
    if tp is bool:
        return isinstance(v, bool)
    if tp is int:
        return isinstance(v, int) and not isinstance(v, bool)
    if tp is float:
        return isinstance(v, (int, float)) and not isinstance(v, bool)
    if tp is str:
        return isinstance(v, str)
    if origin is tuple or tp is tuple:
        args = typing.get_args(tp)
        if not isinstance(v, tuple):
            return False
        if not args:
            return True
        if len(args) == 2 and args[1] is Ellipsis:
            return all(_type_ok(x, args[0]) for x in v)
        return len(args) == len(v) and all(_type_ok(x, a) for x, a in zip(v, args, strict=True))
    if origin is list or tp is list:
        return isinstance(v, (list, tuple))
    if origin is dict or tp is dict:
        return isinstance(v, dict)
    if typing.get_origin(tp) is typing.Literal:
        return v in typing.get_args(tp)
    if is_dataclass(tp):
        return isinstance(v, tp)
    return True


def _type_name(tp) -> str:
    return getattr(tp, "__name__", None) or str(tp).replace("typing.", "")


def deep_merge(a: dict, b: dict) -> dict:
    """b over a, recursively for nested mappings."""
    out = dict(a)
    for k, v in b.items():
        out[k] = deep_merge(out[k], v) if isinstance(v, dict) and isinstance(out.get(k), dict) else v
    return out


# -- layers and provenance -------------------------------------------------------------------
def _leaves(d: dict, prefix: str = ""):
    for k, v in d.items():
        key = f"{prefix}.{k}" if prefix else k
        if isinstance(v, dict) and v:
            yield from _leaves(v, key)
        else:
            yield key, v


def merge_layers(layers: list[tuple[str, dict]]) -> tuple[dict, dict[str, list[tuple[str, Any]]]]:
    """Deep-merge (name, mapping) layers in order; returns the mapping and, per dotted leaf,
    every (layer, value) that set it, in order (the last one wins)."""
    merged: dict = {}
    sources: dict[str, list[tuple[str, Any]]] = {}
    for name, layer in layers:
        merged = deep_merge(merged, layer)
        for key, v in _leaves(layer):
            sources.setdefault(key, []).append((name, v))
    return merged, sources


def parse_assignments(items: list[str] | None, option: str = "--set") -> dict:
    """`["train.epochs=30", "poison.rate=0.05"]` -> nested mapping (values read as YAML)."""
    out: dict = {}
    for item in items or []:
        key, sep, raw = item.partition("=")
        if not sep or not key.strip():
            raise ConfigError(f"{option} takes KEY=VALUE (e.g. train.epochs=30), got {item!r}")
        try:
            value = yaml.safe_load(raw)
        except yaml.YAMLError as e:
            raise ConfigError(f"{option} {item!r}: the value is not valid YAML ({e})") from None
        node = out
        parts = key.strip().split(".")
        for p in parts[:-1]:
            node = node.setdefault(p, {})
            if not isinstance(node, dict):
                raise ConfigError(f"{option} {item!r}: {p} is set to a value and used as a section")
        node[parts[-1]] = value
    return out


def read_yaml(path: str | Path, what: str = "config") -> dict:
    p = Path(path)
    if not p.is_file():
        raise ConfigError(f"{p}: {what} not found")
    try:
        d = yaml.safe_load(p.read_text()) or {}
    except yaml.YAMLError as e:
        raise ConfigError(f"{p}: invalid YAML ({e})") from None
    if not isinstance(d, dict):
        raise ConfigError(f"{p}: a {what} is a mapping of options")
    return d


# -- presets ---------------------------------------------------------------------------------
def preset_names() -> list[str]:
    folder = resources.files(PRESET_PACKAGE).joinpath(PRESET_FOLDER)
    return sorted(p.name[: -len(".yaml")] for p in folder.iterdir() if p.name.endswith(".yaml"))


def load_preset(name: str) -> dict:
    """A preset shipped with semba: a nested mapping of options (`semba/presets/NAME.yaml`)."""
    names = preset_names()
    if name not in names:
        raise ConfigError(f"preset must be one of {names}, got {name!r}")
    text = resources.files(PRESET_PACKAGE).joinpath(PRESET_FOLDER, f"{name}.yaml").read_text()
    d = yaml.safe_load(text) or {}
    if not isinstance(d, dict):
        raise ConfigError(f"preset {name}: not a mapping")
    return d


# -- command-line options from dataclass fields ------------------------------------------------
def _scalar_type(tp):
    union = typing.get_origin(tp) in (typing.Union, types.UnionType)
    a = next(x for x in typing.get_args(tp) if x is not type(None)) if union else tp  # X | None -> X
    origin, items = typing.get_origin(a), typing.get_args(a)
    if origin in (list, tuple) and items and items[0] in (int, float, str) and (origin is list or items[1:] == (...,)):
        return _comma_list(items[0], origin)
    return a if a in (int, float, str) else None


def _comma_list(item: type, kind: type = list):
    """An option holding a list (or a tuple of any length): comma-separated values (--seeds 0,1,2)."""
    def parse(text: str):
        return kind(item(v.strip()) for v in text.split(",") if v.strip())

    parse.__name__ = f"comma-separated {item.__name__}"  # argparse names it in its error
    return parse


def add_options(parser, cls: type, only: list[str] | None = None, skip: tuple[str, ...] = (),
                choices: dict[str, list] | None = None) -> None:
    """One `--name` option per scalar field of `cls` (or those in `only`), its default, type,
    choices and help taken from the field (metadata keys: help, choices, flag, aliases). `choices`
    gives a field the names of a registry the config module cannot import (the models')."""
    hints = _hints(cls)
    for f in fields(cls):
        if (only is not None and f.name not in only) or f.name in skip or not f.init:
            continue
        tp = hints[f.name]
        default = _default_of(f)
        flag = f.metadata.get("flag", "--" + f.name.replace("_", "-"))
        # A field's help is plain text; argparse reads it as a %-format (a bare "25 %" broke --help).
        help_ = f.metadata.get("help", "").replace("%", "%%")
        if tp is bool or default is True or default is False:
            # --name / --no-name: a default of True can be turned off from the command line.
            parser.add_argument(flag, dest=f.name, action=argparse.BooleanOptionalAction, default=default,
                                help=(help_ + f" (default {'on' if default else 'off'})").strip())
            continue
        st = _scalar_type(tp)
        if st is None:
            continue
        if default is MISSING:  # a field without a default is a required option
            kw: dict[str, Any] = {"dest": f.name, "type": st, "required": True}
            default = None
        else:
            kw = {"dest": f.name, "type": st, "default": default}
        if "choices" in f.metadata or f.name in (choices or {}):
            kw["choices"] = list((choices or {}).get(f.name) or f.metadata["choices"])
        if f.metadata.get("aliases"):
            # Earlier spellings read as today's, before argparse checks the choices (not listed).
            kw["type"] = _aliased(st, f.metadata["aliases"])
        shown = ",".join(map(str, default)) if isinstance(default, (list, tuple)) else default
        suffix = "" if default is None else f" (default {shown})".replace("%", "%%")
        parser.add_argument(flag, help=(help_ + suffix).strip(), **kw)


def _aliased(st, aliases: dict):
    def parse(v: str):
        return st(aliases.get(v, v))

    parse.__name__ = getattr(st, "__name__", "value")  # argparse names the type in its errors
    return parse


def options_of(args, cls: type, only: list[str] | None = None) -> dict:
    """The values of the options `add_options` made, as a mapping for `from_mapping`."""
    names = {f.name for f in fields(cls) if only is None or f.name in only}
    return {k: v for k, v in vars(args).items() if k in names}


__all__ = ["add_options", "deep_merge", "from_mapping", "load_preset", "merge_layers", "options_of",
           "parse_assignments", "preset_names", "read_yaml", "to_mapping"]
