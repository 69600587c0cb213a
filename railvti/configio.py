"""Loading nested frozen dataclasses from mappings and TOML files.

:func:`from_mapping` builds a (nested) dataclass from a plain mapping such as
the one :mod:`tomllib` returns, checking every key and value against the
dataclass' type annotations; :func:`to_mapping` is its inverse (tuples become
lists, enumerations their values), so ``from_mapping(cls, to_mapping(obj)) ==
obj``. Errors are :class:`railvti.errors.ConfigError` whose message names the
full key path, what was expected and what arrived, e.g.::

    run.toml: key 'vehicle.k1v': expected a number (float), got str 'abc'
    run.toml: unknown key 'track.pad_stifness' (did you mean 'pad_stiffness'?)
    run.toml: unknown key 'track3d.length' (did you mean 'track.length'?)
    run.toml: key 'track.pad_stiffness': expected a value > 0, got 0.0

Supported field types: ``float`` (an ``int`` is accepted), ``int``, ``bool``,
``str``, :class:`enum.Enum` subclasses (given by value), ``tuple[X, ...]`` and
fixed-length ``tuple[X, Y, Z]``, nested dataclasses, ``Optional[X]`` and
``X | None``. Annotations are resolved with :func:`typing.get_type_hints`, so
modules using ``from __future__ import annotations`` work.

One way for each check: a field declares its bounds as metadata (:data:`BOUNDS`),
which :func:`check_fields` checks when a configuration type is built (a TOML file's
and Python's alike); enumerations are converted by :func:`member` alone.
"""

from __future__ import annotations

import dataclasses
import difflib
import enum
import functools
import math
import operator
import types
import typing
from collections.abc import Callable, Iterator, Mapping
from os import PathLike
from pathlib import Path
from typing import Any, TypeVar

from .errors import ConfigError

__all__ = [
    "from_mapping",
    "load_toml",
    "to_mapping",
    "member",
    "check_fields",
    "BOUNDS",
]

T = TypeVar("T")
E = TypeVar("E", bound=enum.Enum)

_NoneType = type(None)


def _describe(value: Any) -> str:
    """``str 'abc'``-style description of a received value for messages."""
    text = repr(value)
    if len(text) > 60:
        text = text[:57] + "..."
    return f"{type(value).__name__} {text}"


def _type_name(tp: Any) -> str:
    if isinstance(tp, type):
        return tp.__name__
    return str(tp).replace("typing.", "")


class _Loader:
    """Carries the message prefix (``where``) and the type loaded (``root``, whose keys
    the suggestions for an unknown key search) through the recursion."""

    def __init__(self, where: str, root: type):
        self.where = where
        self.root = root

    # -- messages ---------------------------------------------------------
    def _prefix(self) -> str:
        return f"{self.where}: " if self.where else ""

    def error(self, path: str, expected: str, value: Any) -> ConfigError:
        where = f"key {path!r}" if path else "top level"
        return ConfigError(f"{self._prefix()}{where}: expected {expected}, got {_describe(value)}")

    # -- conversion -------------------------------------------------------
    def convert(self, tp: Any, value: Any, path: str) -> Any:
        origin = typing.get_origin(tp)
        if origin is typing.Union or origin is types.UnionType:
            return self._union(typing.get_args(tp), value, path)
        if tp is Any:
            return value
        if dataclasses.is_dataclass(tp) and isinstance(tp, type):
            return self.dataclass(tp, value, path)
        if isinstance(tp, type) and issubclass(tp, enum.Enum):
            return self._enum(tp, value, path)
        if origin is tuple:
            return self._tuple(typing.get_args(tp), value, path)
        if tp is bool:
            if isinstance(value, bool):
                return value
            raise self.error(path, "a boolean (true or false)", value)
        if tp is int:
            if isinstance(value, int) and not isinstance(value, bool):
                return value
            raise self.error(path, "an integer (int)", value)
        if tp is float:
            # TOML has nan and inf; no railvti option means either
            if isinstance(value, (int, float)) and not isinstance(value, bool):
                if math.isfinite(value):
                    return float(value)
                raise self.error(path, "a finite number", value)
            raise self.error(path, "a number (float)", value)
        if tp is str:
            if isinstance(value, str):
                return value
            raise self.error(path, "a string (str)", value)
        raise ConfigError(
            f"{self._prefix()}key {path!r}: field type {_type_name(tp)} is not supported "
            "by railvti.configio"
        )

    def _union(self, args: tuple, value: Any, path: str) -> Any:
        if value is None and _NoneType in args:
            return None
        candidates = [a for a in args if a is not _NoneType]
        if len(candidates) == 1:
            return self.convert(candidates[0], value, path)
        for cand in candidates:
            try:
                return self.convert(cand, value, path)
            except ConfigError:
                continue
        names = " or ".join(_type_name(a) for a in args)
        raise self.error(path, f"one of {names}", value)

    def _enum(self, tp: type[E], value: Any, path: str) -> E:
        return member(tp, value, f"{self._prefix()}key {path!r}")

    def _tuple(self, args: tuple, value: Any, path: str) -> tuple:
        if not isinstance(value, (list, tuple)):
            raise self.error(path, f"an array ({_tuple_name(args)})", value)
        if len(args) == 2 and args[1] is Ellipsis:
            types_ = [args[0]] * len(value)
        else:
            types_ = list(args)
            if len(value) != len(types_):
                raise self.error(
                    path, f"an array of {len(types_)} items ({_tuple_name(args)})", value
                )
        pairs = enumerate(zip(types_, value, strict=True))
        return tuple(self.convert(t, v, f"{path}[{i}]") for i, (t, v) in pairs)

    def dataclass(self, cls: type, data: Any, path: str) -> Any:
        if not isinstance(data, Mapping):
            raise self.error(path, f"a table ({cls.__name__})", data)
        hints = typing.get_type_hints(cls)
        fields = {f.name: f for f in dataclasses.fields(cls) if f.init}
        kwargs: dict[str, Any] = {}
        for key, value in data.items():
            sub = f"{path}.{key}" if path else str(key)
            if key not in fields:
                msg = f"{self._prefix()}unknown key {sub!r}"
                # the key of another section first: one quantity has one key
                elsewhere = [repr(k) for k in _keys_named(self.root, str(key))]
                close = difflib.get_close_matches(str(key), list(fields), n=1)
                if elsewhere:
                    msg += f" (did you mean {' or '.join(elsewhere)}?)"
                elif close:
                    msg += f" (did you mean {close[0]!r}?)"
                else:
                    msg += f" ({cls.__name__} has keys: {', '.join(fields)})"
                raise ConfigError(msg)
            kwargs[key] = self.convert(hints[key], value, sub)
        for name, f in fields.items():
            if name in kwargs:
                continue
            if f.default is dataclasses.MISSING and f.default_factory is dataclasses.MISSING:
                sub = f"{path}.{name}" if path else name
                raise ConfigError(
                    f"{self._prefix()}missing key {sub!r} ({_type_name(hints[name])})"
                )
        try:
            return cls(**kwargs)
        except ConfigError as exc:
            # the classes' own checks (check_fields among them) name no file
            if str(exc).startswith(self._prefix()):
                raise
            raise ConfigError(f"{self._prefix()}{exc}") from exc.__cause__
        except (ValueError, TypeError) as exc:
            where = f"key {path!r}" if path else "top level"
            raise ConfigError(f"{self._prefix()}{where}: invalid {cls.__name__}: {exc}") from exc


def member(tp: type[E], value: Any, subject: str) -> E:
    """The member of the enumeration ``tp`` that ``value`` is or names (by its value).

    The one conversion of enumerations: the loader's, and that of the functions taking
    a value or a member (``meshes=("default", "fine")``).

    Raises
    ------
    ConfigError
        ``{subject}: expected one of 'a', 'b' (Tp), got str 'x'``, with the closest
        value as a suggestion.
    """
    if isinstance(value, tp):
        return value
    for m in tp:
        if type(value) is type(m.value) and value == m.value:
            return m
    valid = [m.value for m in tp]
    msg = (
        f"{subject}: expected one of {', '.join(repr(v) for v in valid)} ({tp.__name__}), "
        f"got {_describe(value)}"
    )
    if isinstance(value, str):
        close = difflib.get_close_matches(value, [str(v) for v in valid], n=1)
        if close:
            msg += f" (did you mean {close[0]!r}?)"
    raise ConfigError(msg)


def _keys_named(cls: type, name: str, prefix: str = "") -> list[str]:
    """The dotted keys of the dataclass tree ``cls`` whose last part is ``name``."""
    hints = typing.get_type_hints(cls)
    out = []
    for f in dataclasses.fields(cls):
        if f.name == name:
            out.append(prefix + name)
        if dataclasses.is_dataclass(hints[f.name]):
            out += _keys_named(hints[f.name], name, f"{prefix}{f.name}.")
    return out


def _tuple_name(args: tuple) -> str:
    if len(args) == 2 and args[1] is Ellipsis:
        return f"tuple[{_type_name(args[0])}, ...]"
    return f"tuple[{', '.join(_type_name(a) for a in args)}]"


def from_mapping(cls: type[T], data: Mapping[str, Any], *, where: str = "") -> T:
    """Build the dataclass ``cls`` from a nested mapping, checking keys and types.

    Parameters
    ----------
    cls : dataclass type
        Target type; nested dataclass fields are built from nested mappings.
        Keys missing from ``data`` take the field defaults.
    data : mapping
        Plain data (e.g. the result of :func:`tomllib.load`).
    where : str
        Prefix of error messages, typically the file name.

    Returns
    -------
    cls instance

    Raises
    ------
    ConfigError
        Unknown key (with a suggestion of the closest valid key), missing
        required key, or a value of the wrong type; the message names the
        full dotted key path.
    """
    if not (dataclasses.is_dataclass(cls) and isinstance(cls, type)):
        raise TypeError(f"from_mapping needs a dataclass type, got {cls!r}")
    return _Loader(where, cls).dataclass(cls, data, "")


def load_toml(cls: type[T], path: str | PathLike[str]) -> T:
    """Read a TOML file and build ``cls`` from it with :func:`from_mapping`.

    Error messages are prefixed by the file name. Needs Python >= 3.11
    (:mod:`tomllib`).
    """
    import tomllib

    p = Path(path)
    try:
        raw = p.read_bytes()
    except OSError as exc:
        raise ConfigError(f"{p}: cannot read configuration: {exc.strerror or exc}") from exc
    try:
        data = tomllib.loads(raw.decode("utf-8"))
    except UnicodeDecodeError as exc:
        raise ConfigError(f"{p}: not UTF-8 text: {exc}") from exc
    except tomllib.TOMLDecodeError as exc:
        raise ConfigError(f"{p}: invalid TOML: {exc}") from exc
    return from_mapping(cls, data, where=str(p))


def _plain(value: Any) -> Any:
    if dataclasses.is_dataclass(value) and not isinstance(value, type):
        return to_mapping(value)
    if isinstance(value, enum.Enum):
        return value.value
    if isinstance(value, (tuple, list)):
        return [_plain(v) for v in value]
    if isinstance(value, Mapping):
        return {k: _plain(v) for k, v in value.items()}
    return value


def to_mapping(obj: Any) -> dict[str, Any]:
    """Plain nested ``dict`` of a dataclass instance (inverse of :func:`from_mapping`).

    Tuples become lists and enumerations their values; ``None`` values are
    kept (TOML cannot store them: drop them before writing TOML, which is
    only lossless where the field's default is ``None``).
    """
    if not (dataclasses.is_dataclass(obj) and not isinstance(obj, type)):
        raise TypeError(f"to_mapping needs a dataclass instance, got {type(obj).__name__}")
    return {f.name: _plain(getattr(obj, f.name)) for f in dataclasses.fields(obj) if f.init}


#: ``metadata`` keys of a dataclass field that bound its numbers, with their comparison:
#: ``field(default=1.0, metadata={"gt": 0.0})`` is a number > 0, ``{"gt": -1.0, "lt": 0.5}``
#: one in (-1, 0.5). Plain data, so that the library folders declare their ranges without
#: importing the application; :func:`check_fields` checks them.
BOUNDS: dict[str, Callable[[float, float], bool]] = {
    "gt": operator.gt,
    "ge": operator.ge,
    "lt": operator.lt,
    "le": operator.le,
}
_SYMBOLS = {"gt": ">", "ge": ">=", "lt": "<", "le": "<="}


def _accepted(bounds: Mapping[str, float]) -> str:
    """``> 0``, ``>= 0`` or ``in (0, 90)``: what the :data:`BOUNDS` of a field accept."""
    lower = [k for k in ("gt", "ge") if k in bounds]
    upper = [k for k in ("lt", "le") if k in bounds]
    if lower and upper:
        lo, hi = lower[0], upper[0]
        left, right = "(" if lo == "gt" else "[", ")" if hi == "lt" else "]"
        return f"in {left}{bounds[lo]:g}, {bounds[hi]:g}{right}"
    (k,) = lower or upper
    return f"{_SYMBOLS[k]} {bounds[k]:g}"


def _check_value(key: str, value: Any, metadata: Mapping[str, Any]) -> None:
    """A number (or each number of a tuple) of option ``key``: finite and within its
    field's :data:`BOUNDS`."""
    bounds = {k: b for k, b in metadata.items() if k in BOUNDS}
    for v in value if isinstance(value, tuple) else (value,):
        if isinstance(v, bool) or not isinstance(v, int | float):
            continue
        if isinstance(v, float) and not math.isfinite(v):
            raise ConfigError(f"key {key!r}: expected a finite number, got {v}")
        if not all(BOUNDS[k](v, b) for k, b in bounds.items()):
            raise ConfigError(f"key {key!r}: expected a value {_accepted(bounds)}, got {v}")


@functools.cache
def _enum_fields(cls: type) -> dict[str, tuple[type[enum.Enum], ...]]:
    """The enumerations each field of the dataclass ``cls`` holds, from its type hints
    (``Kind``, ``Kind | None``, ``tuple[Kind, ...]``); fields without one are left out."""
    kinds = {}
    for name, hint in typing.get_type_hints(cls).items():
        found = tuple(dict.fromkeys(_enums_in(hint)))
        if found:
            kinds[name] = found
    return kinds


def _enums_in(hint: Any) -> Iterator[type[enum.Enum]]:
    if isinstance(hint, type) and issubclass(hint, enum.Enum):
        yield hint
    for arg in typing.get_args(hint):
        yield from _enums_in(arg)


def _check_member(key: str, value: Any, kinds: tuple[type[enum.Enum], ...]) -> None:
    """An enumeration field holds members (``None`` where its type allows it): a TOML
    file gives their values, which the loader converts; Python gives the members."""
    for v in value if isinstance(value, tuple) else (value,):
        if v is not None and not isinstance(v, kinds):
            kind = kinds[0].__name__
            raise ConfigError(
                f"key {key!r}: expected a {kind} member, got {_describe(v)} (e.g. {kind}({v!r}))"
            )


def check_fields(obj: Any, prefix: str = "") -> None:
    """Check every field of a dataclass tree: a number is finite and within its field's
    :data:`BOUNDS` (each element of a tuple of numbers alike), an enumeration field
    holds members.

    The one check of the declared ranges: the configuration types call it when they are
    built, from a file or from Python alike.

    Raises
    ------
    ConfigError
        Naming the dotted key, the value and what is accepted.
    """
    kinds = _enum_fields(obj.__class__)
    for f in dataclasses.fields(obj):
        value = getattr(obj, f.name)
        key = f"{prefix}{f.name}"
        if dataclasses.is_dataclass(value) and not isinstance(value, type):
            check_fields(value, key + ".")
        else:
            _check_value(key, value, f.metadata)
            if f.name in kinds:
                _check_member(key, value, kinds[f.name])
