"""Configuration as dataclasses: flags generated from fields, TOML files, and the resolved JSON record.

Precedence: a flag given on the command line > the same key in ``--config FILE`` (TOML) > the
dataclass default. A relative path in the file (``out``, ``data``, ...: PATH_SETTINGS) is taken from the
file's folder. Field ``frame_offset`` is flag ``--frame-offset`` and TOML key ``frame_offset`` (or
``frame-offset``). Nested dataclass fields are TOML tables (``[world]``, ``[flight]``) and have no flags.
Every problem is a :class:`UserError` naming the key and the fix.
"""

from __future__ import annotations

import argparse
import dataclasses
import tomllib
import typing
from pathlib import Path

from scenegen.errors import UserError


def _is_dataclass_type(tp) -> bool:
    return isinstance(tp, type) and dataclasses.is_dataclass(tp)


def _field_types(cls) -> dict[str, typing.Any]:
    return typing.get_type_hints(cls)


def _base_type(tp):
    """Optional[X] / X | None -> X; list[X] stays list[X]."""
    args = [a for a in typing.get_args(tp) if a is not type(None)]
    if typing.get_origin(tp) in (typing.Union, getattr(__import__("types"), "UnionType", None)) and len(args) == 1:
        return args[0]
    return tp


def add_dataclass_arguments(parser: argparse.ArgumentParser, cls, help_texts: dict[str, str] | None = None,
                            choices: dict[str, list] | None = None, skip: tuple[str, ...] = ()) -> None:
    """One flag per scalar/list field of cls, default None (= not given), plus --config FILE."""
    help_texts, choices = help_texts or {}, choices or {}
    types = _field_types(cls)
    for f in dataclasses.fields(cls):
        if f.name in skip:
            continue
        tp = _base_type(types[f.name])
        if _is_dataclass_type(tp):
            continue
        flag = "--" + f.name.replace("_", "-")
        default = f.default if f.default is not dataclasses.MISSING else (
            f.default_factory() if f.default_factory is not dataclasses.MISSING else None)
        text = help_texts.get(f.name, "")
        text = f"{text} (default: {default})" if text else f"default: {default}"
        kwargs = dict(dest=f.name, default=None, help=text)
        if tp is bool:
            parser.add_argument(flag, action=argparse.BooleanOptionalAction, **kwargs)
        elif typing.get_origin(tp) is list:
            (item,) = typing.get_args(tp) or (str,)
            parser.add_argument(flag, nargs="+", type=item, **kwargs)
        else:
            parser.add_argument(flag, type=tp if tp in (int, float) else str, choices=choices.get(f.name), **kwargs)
    parser.add_argument("--config", dest="config", default=None, metavar="FILE",
                        help="TOML file with any of these settings (flags given here win)")


def load_toml(path: str | Path) -> dict:
    path = Path(path)
    if not path.is_file():
        raise UserError(f"config file {path} does not exist")
    try:
        return tomllib.loads(path.read_text())
    except (tomllib.TOMLDecodeError, UnicodeDecodeError) as exc:
        raise UserError(f"config file {path} is not valid TOML ({exc}); fix the line it names") from exc


def _coerce(value, tp, key: str):
    tp = _base_type(tp)
    if value is None:
        return None
    try:
        if tp is bool:
            if not isinstance(value, bool):
                raise TypeError
            return value
        if tp is int:
            if isinstance(value, bool) or (isinstance(value, float) and not value.is_integer()):
                raise TypeError
            return int(value)
        if tp is float:
            if isinstance(value, bool):
                raise TypeError
            return float(value)
        if tp is str:
            if not isinstance(value, str):
                raise TypeError
            return value
        origin = typing.get_origin(tp)
        if origin in (list, tuple):
            items = typing.get_args(tp)
            if not isinstance(value, (list, tuple)):
                raise TypeError
            item_t = items[0] if items else str
            coerced = [_coerce(v, item_t, key) for v in value]
            return coerced if origin is list else tuple(coerced)
    except (TypeError, ValueError):
        raise UserError(f"setting {key!r} = {value!r} has the wrong type; it must be {getattr(tp, '__name__', tp)}")
    return value


def build_dataclass(cls, values: dict, where: str = "config"):
    """cls(**values) with nested tables, unknown keys rejected, types checked."""
    types = _field_types(cls)
    names = {f.name for f in dataclasses.fields(cls)}
    kwargs = {}
    for raw_key, value in values.items():
        key = raw_key.replace("-", "_")
        if key not in names:
            raise UserError(f"unknown setting {raw_key!r} in {where}; known settings: {', '.join(sorted(names))}")
        tp = _base_type(types[key])
        if _is_dataclass_type(tp):
            if not isinstance(value, dict):
                raise UserError(f"setting {raw_key!r} in {where} must be a table ([{raw_key}])")
            kwargs[key] = build_dataclass(tp, value, f"[{raw_key}] of {where}")
        else:
            kwargs[key] = _coerce(value, tp, raw_key)
    try:
        return cls(**kwargs)
    except (TypeError, ValueError) as exc:
        raise UserError(f"invalid {where}: {exc}") from exc


# Settings that name files or folders: a relative one in a --config file is taken from that file's folder (as a
# person reading the file expects), one given as a flag from the current folder.
PATH_SETTINGS = frozenset({"out", "data", "real", "val_data", "init", "imagenet_weights", "colmap", "spec_dir"})


def _from_folder(value, folder: Path):
    if isinstance(value, list):
        return [_from_folder(v, folder) for v in value]
    if isinstance(value, str) and value and not Path(value).expanduser().is_absolute():
        return str(folder / value)
    return value


def resolve_config(cls, args: argparse.Namespace | None = None, config_path: str | Path | None = None):
    """Defaults <- TOML file <- flags given; returns an instance of cls."""
    values: dict = {}
    path = config_path if config_path is not None else getattr(args, "config", None)
    where = "the command line"
    if path:
        folder = Path(path).parent
        values.update({k: _from_folder(v, folder) if k.replace("-", "_") in PATH_SETTINGS else v
                       for k, v in load_toml(path).items()})
        where = f"config file {path}"
    if args is not None:
        names = {f.name for f in dataclasses.fields(cls)}
        for key, value in vars(args).items():
            if key in names and value is not None:
                values[key] = value
    return build_dataclass(cls, values, where)


def to_json(obj) -> dict:
    """The resolved configuration as JSON-ready dict (can be read back by build_dataclass)."""
    return dataclasses.asdict(obj)
