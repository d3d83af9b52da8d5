"""Validated YAML configuration.

Every parameter file of the stack is read through :class:`Section`, which checks each
value once at load (type, range, allowed choices) and names the file, the dotted key, the
offending value and what is allowed when it refuses one. Unknown keys are refused too, so
a misspelt parameter never silently falls back to a default.

A file is named by a path or by ``package://<package>/<path>`` (:func:`resolve_path`: the
installed copy, found through the ament index). Any file may start from another:
``extends: <yaml path>`` (relative to the extending file, or a ``package://`` name)
reads that file first and deep-merges the extending file's keys over it (mappings merge key
by key, any other value replaces). The merged mapping is validated as one file, errors name
the whole chain, and chains that loop are refused. So a variant (another tyre set, a retuned
controller) states only what differs, and no parameter file is copied.
"""

from __future__ import annotations

import math
import os
import pathlib
import re
import tempfile
from typing import Any
from collections.abc import Iterable, Mapping

import yaml


class ConfigError(ValueError):
    """A parameter file or value that cannot be used; the message says where and why."""


PACKAGE_SCHEME = "package://"
"""Prefix of a file in an installed package: ``package://<package>/<path in its share directory>``."""


def resolve_path(path: str | os.PathLike) -> pathlib.Path:
    """The file ``path`` names: ``package://<pkg>/<rest>`` in that package's share directory.

    The package is found through the ament index (AMENT_PREFIX_PATH), as ``ros2 pkg prefix``
    finds it; any other path is used as given (absolute, or relative to the current directory).
    """
    text = os.fspath(path)
    if not text.startswith(PACKAGE_SCHEME):
        return pathlib.Path(text)
    package, _, rest = text[len(PACKAGE_SCHEME):].partition("/")
    return package_share(package, text) / rest


def writable_dir(path: str | os.PathLike, what: str) -> pathlib.Path:
    """``path`` as a directory this process can write into, made if missing; ConfigError naming ``what``.

    Checked before a long run, so that its results are not lost at the end for want of a folder.
    """
    folder = pathlib.Path(path)
    try:
        folder.mkdir(parents=True, exist_ok=True)
        tempfile.TemporaryFile(dir=folder).close()
    except OSError as exc:
        raise ConfigError(f"{what} = {os.fspath(path)!r} is not a directory this process can write "
                          f"({exc.strerror or exc})") from None
    return folder


def package_share(package: str, what: str = "") -> pathlib.Path:
    """The installed share directory of ``package`` (ConfigError naming ``what`` when not found)."""
    from ament_index_python.packages import PackageNotFoundError, get_package_share_directory
    try:
        return pathlib.Path(get_package_share_directory(package))
    except (PackageNotFoundError, ValueError):
        raise ConfigError(f"{what or package}: package {package!r} is not installed in the ament index "
                          f"(AMENT_PREFIX_PATH={os.environ.get('AMENT_PREFIX_PATH', '')!r}); build the "
                          "workspace and source it (source scripts/env.sh)") from None


def load_yaml(path: str | pathlib.Path) -> Section:
    """Read a YAML mapping from ``path`` (``extends`` merged) as the root :class:`Section`.

    ``path`` may be a ``package://`` name (:func:`resolve_path`).
    """
    data, chain = read_extending(resolve_path(path))
    return Section(data, source=" extending ".join(str(p) for p in chain))


EXTENDS_KEY = "extends"
"""Key naming the file a parameter file starts from (path relative to the extending file)."""


def read_extending(path: pathlib.Path, seen: tuple[pathlib.Path, ...] = ()
                   ) -> tuple[dict[str, Any], tuple[pathlib.Path, ...]]:
    """The mapping of ``path`` merged over the files it extends, and the chain of files read.

    ``seen`` holds the extending files already on the chain (resolved); meeting one again is a
    cycle and refused.
    """
    data = read_mapping(path)
    base = data.pop(EXTENDS_KEY, None)
    if base is None:
        return data, (path,)
    if not isinstance(base, str) or not base:
        raise ConfigError(f"{path}: {EXTENDS_KEY} = {base!r} must be a non-empty string "
                          f"(a YAML path relative to {path.parent})")
    base_path = resolve_path(base)
    if not base_path.is_absolute() and not base.startswith(PACKAGE_SCHEME):
        base_path = path.parent / base_path
    chain = (*seen, path.resolve())
    if base_path.resolve() in chain:
        loop = " -> ".join(str(p) for p in (*chain, base_path.resolve()))
        raise ConfigError(f"{path}: {EXTENDS_KEY} = {base!r} makes a cycle ({loop}); "
                          f"allowed: a chain of distinct files")
    try:
        base_data, base_chain = read_extending(base_path, chain)
    except ConfigError as exc:
        raise ConfigError(f"{exc} (extended by {path})") from None
    return deep_merge(base_data, data), (path, *base_chain)


def deep_merge(base: dict, override: dict) -> dict:
    """``base`` with ``override``'s keys over it: nested mappings merge, other values replace."""
    merged = dict(base)
    for key, value in override.items():
        if isinstance(value, dict) and isinstance(merged.get(key), dict):
            merged[key] = deep_merge(merged[key], value)
        else:
            merged[key] = value
    return merged


class _Loader(yaml.SafeLoader):
    """PyYAML's safe loader that also reads exponent floats without a dot (``1e-06``) as numbers.

    PyYAML follows YAML 1.1, whose float pattern needs a dot, so ``1e-06`` (what Python prints
    for 0.000001) would arrive as the string '1e-06'; YAML 1.2 and every other reader take it as
    a float.
    """


_Loader.add_implicit_resolver("tag:yaml.org,2002:float",
                              re.compile(r"^[-+]?[0-9][0-9_]*(?:\.[0-9_]*)?[eE][-+]?[0-9]+$"),
                              list("-+0123456789"))


def read_mapping(path: str | pathlib.Path) -> dict[str, Any]:
    """The top-level YAML mapping of ``path`` as a plain dict (ConfigError if unreadable or not a mapping)."""
    path = resolve_path(path)
    try:
        data = yaml.load(path.read_text(), Loader=_Loader)
    except FileNotFoundError:
        raise ConfigError(f"{path}: file not found") from None
    except IsADirectoryError:
        raise ConfigError(f"{path}: is a directory, not a YAML file") from None
    except UnicodeDecodeError:
        raise ConfigError(f"{path}: not a text file (not UTF-8)") from None
    except OSError as exc:
        raise ConfigError(f"{path}: cannot be read: {exc.strerror}") from None
    except yaml.YAMLError as exc:
        raise ConfigError(f"{path}: not valid YAML: {' '.join(str(exc).split())}") from None
    if not isinstance(data, Mapping):
        raise ConfigError(f"{path}: top level must be a mapping, got {type(data).__name__}")
    return dict(data)


def load_with_overrides(path: str | os.PathLike, overrides: Iterable[str] = ()) -> Section:
    """Root section of ``path`` with ``key=value`` / ``a.b=value`` overrides merged in first.

    Values are parsed as YAML, so an override is checked exactly like the file's own value.
    """
    path = resolve_path(path)
    data = read_mapping(path)
    for item in overrides:
        key, sep, text = item.partition("=")
        if not sep:
            raise ConfigError(f"override {item!r} must be key=value")
        *parents, leaf = key.split(".")
        node = data
        for part in parents:
            node = node.setdefault(part, {})
            if not isinstance(node, dict):
                raise ConfigError(f"override {item!r}: {part} is not a section")
        node[leaf] = yaml.safe_load(text)
    return Section(data, source=f"{path}{' (+ overrides)' if overrides else ''}")


class Section:
    """A mapping of parameters with typed, range-checked accessors."""

    def __init__(self, data: Mapping[str, Any], source: str, prefix: str = "") -> None:
        """Wrap ``data`` read from ``source``; ``prefix`` is the dotted path to it."""
        self._data = dict(data)
        self._source = source
        self._prefix = prefix
        self._used: set[str] = set()

    @property
    def source(self) -> str:
        """The file (or extends chain) this section was read from."""
        return self._source

    def _where(self, key: str) -> str:
        return f"{self._source}: {self._prefix}{key}"

    def _get(self, key: str, default: Any) -> Any:
        self._used.add(key)
        if key in self._data:
            return self._data[key]
        if default is _REQUIRED:
            raise ConfigError(f"{self._where(key)} is missing")
        return default

    def has(self, key: str) -> bool:
        """True when ``key`` is present."""
        return key in self._data

    def keys(self) -> list[str]:
        """Keys present in this section."""
        return list(self._data)

    def number(self, key: str, lo: float | None = None, hi: float | None = None,
               default: Any = None, *, open_lo: bool = False) -> float:
        """A finite real in [lo, hi] (or (lo, hi] with ``open_lo``); required unless default."""
        value = self._get(key, _REQUIRED if default is None else default)
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise ConfigError(f"{self._where(key)} = {value!r} must be a number")
        value = float(value)
        bad_lo = lo is not None and (value <= lo if open_lo else value < lo)
        bad_hi = hi is not None and value > hi
        if not math.isfinite(value) or bad_lo or bad_hi:
            left = "(" if open_lo else "["
            raise ConfigError(f"{self._where(key)} = {value!r} is outside the allowed range "
                              f"{left}{_fmt(lo, '-inf')}, {_fmt(hi, 'inf')}]")
        return value

    def integer(self, key: str, lo: int | None = None, hi: int | None = None,
                default: Any = None) -> int:
        """An integer in [lo, hi]."""
        value = self._get(key, _REQUIRED if default is None else default)
        if isinstance(value, bool) or not isinstance(value, int):
            raise ConfigError(f"{self._where(key)} = {value!r} must be an integer")
        if (lo is not None and value < lo) or (hi is not None and value > hi):
            raise ConfigError(f"{self._where(key)} = {value!r} is outside the allowed range "
                              f"[{_fmt(lo, '-inf')}, {_fmt(hi, 'inf')}]")
        return value

    def flag(self, key: str, default: Any = None) -> bool:
        """A boolean."""
        value = self._get(key, _REQUIRED if default is None else default)
        if not isinstance(value, bool):
            raise ConfigError(f"{self._where(key)} = {value!r} must be true or false")
        return value

    def choice(self, key: str, options: Iterable[str], default: Any = None) -> str:
        """A string out of ``options``."""
        options = list(options)
        value = self._get(key, _REQUIRED if default is None else default)
        if value not in options:
            raise ConfigError(f"{self._where(key)} = {value!r} is not one of {options}")
        return value

    def text(self, key: str, default: Any = None) -> str:
        """Any string."""
        value = self._get(key, _REQUIRED if default is None else default)
        if not isinstance(value, str):
            raise ConfigError(f"{self._where(key)} = {value!r} must be a string")
        return value

    def words(self, key: str, allowed: Iterable[str] = (), non_empty: bool = False) -> list[str]:
        """A list of distinct strings, each one of ``allowed`` when given; at least one with ``non_empty``."""
        value = self._get(key, _REQUIRED)
        allowed = list(allowed)
        if (not isinstance(value, list) or not all(isinstance(v, str) for v in value)
                or len(set(value)) != len(value) or (non_empty and not value)):
            raise ConfigError(f"{self._where(key)} = {value!r} must be a {'non-empty ' if non_empty else ''}"
                              "list of distinct strings")
        bad = [v for v in value if allowed and v not in allowed]
        if bad:
            raise ConfigError(f"{self._where(key)} = {value!r}: {bad} not one of {allowed}")
        return value

    def scalar(self, key: str) -> str | bool | int | float:
        """A string, boolean or number, as it is (for values passed on, e.g. ROS parameters)."""
        value = self._get(key, _REQUIRED)
        if not isinstance(value, (str, bool, int, float)):
            raise ConfigError(f"{self._where(key)} = {value!r} must be a string, boolean or number")
        return value

    def vector(self, key: str, length: int, lo: float | None = None,
               hi: float | None = None) -> tuple[float, ...]:
        """A list of ``length`` finite reals, each in [lo, hi]."""
        value = self._get(key, _REQUIRED)
        if not isinstance(value, list) or len(value) != length:
            raise ConfigError(f"{self._where(key)} = {value!r} must be a list of {length} numbers")
        probe = Section({str(i): v for i, v in enumerate(value)}, self._source,
                        f"{self._prefix}{key}[")
        return tuple(probe.number(str(i), lo, hi) for i in range(length))

    def section(self, key: str) -> Section:
        """The nested mapping under ``key``."""
        value = self._get(key, _REQUIRED)
        if not isinstance(value, Mapping):
            raise ConfigError(f"{self._where(key)} must be a mapping")
        return Section(value, self._source, f"{self._prefix}{key}.")

    def section_unless(self, key: str, word: str) -> Section | None:
        """The nested mapping under ``key``, or None when ``key`` holds the marker ``word`` (e.g. rigid)."""
        value = self._get(key, _REQUIRED)
        if value == word:
            return None
        if not isinstance(value, Mapping):
            raise ConfigError(f"{self._where(key)} = {value!r} must be a mapping or {word!r}")
        return Section(value, self._source, f"{self._prefix}{key}.")

    def finish(self) -> None:
        """Refuse keys that no accessor read (misspelt or unsupported parameters)."""
        unknown = sorted(set(self._data) - self._used)
        if unknown:
            names = ", ".join(self._prefix + k for k in unknown)
            raise ConfigError(f"{self._source}: unknown key(s) {names}")


_REQUIRED = object()


def _fmt(bound: float | None, inf: str) -> str:
    return inf if bound is None else f"{bound:g}"
