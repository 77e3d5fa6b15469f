"""Python values made into what the CLI's flags take: the configuration
(a file's path, or a dict of keys), the variants of a sweep and the points
it leaves out. The flags themselves are named, parsed and checked by the
extension with the CLI's own types."""

from __future__ import annotations

import os
from typing import Any, Iterable, Mapping, Optional, Union

PathLike = Union[str, "os.PathLike[str]"]


def flatten(table: Mapping[str, Any], prefix: str = "") -> list[tuple[str, Any]]:
    """Nested or dotted keys as dotted ones, in order."""
    out: list[tuple[str, Any]] = []
    for k, v in table.items():
        key = f"{prefix}{k}"
        if isinstance(v, Mapping):
            out.extend(flatten(v, key + "."))
        else:
            out.append((key, v))
    return out


def config_and_keys(config: Any, keys: Mapping[str, Any]) -> tuple[Optional[str], list[tuple[str, Any]]]:
    """The configuration file's path (if ``config`` is one) and the keys:
    those of a ``config`` dict, then ``keys`` (a later key wins)."""
    path = None
    pairs: list[tuple[str, Any]] = []
    if config is None:
        pass
    elif isinstance(config, (str, os.PathLike)):
        path = os.fspath(config)
    elif isinstance(config, Mapping):
        pairs.extend(flatten(config))
    else:
        raise ValueError(
            f"invalid config={config!r}: a TOML file's path or a dict of configuration keys, "
            f"not {type(config).__name__}"
        )
    pairs.extend(flatten(keys))
    return path, pairs


def _text(v: Any) -> str:
    """A value as ``--vary`` and ``--variant`` take it."""
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, os.PathLike):
        return os.fspath(v)
    return str(v)


def _is_list(v: Any) -> bool:
    return isinstance(v, Iterable) and not isinstance(v, (str, bytes, Mapping))


def vary_flags(vary: Any) -> Optional[list[str]]:
    """``{"silo.wall_friction": [0.3, 0.6]}`` as ``--vary`` takes it."""
    if vary is None:
        return None
    if not isinstance(vary, Mapping):
        raise ValueError(f"invalid vary={vary!r}: a dict of configuration keys, each with its values")
    for key, values in vary.items():
        if not isinstance(key, str) or not key or (_is_list(values) and not list(values)):
            raise ValueError(f"invalid vary={vary!r}: each key a dotted configuration key, with at least one value")
    return [f"{key}=" + ",".join(_text(v) for v in (values if _is_list(values) else [values])) for key, values in vary.items()]


def variant_flags(variants: Any) -> Optional[list[str]]:
    """``[{"silo.width": 30, "silo.grains": 1050}]`` as ``--variant`` takes it."""
    if variants is None:
        return None
    if not _is_list(variants) or not all(isinstance(v, Mapping) for v in variants):
        raise ValueError(f"invalid variants={variants!r}: a list of dicts of configuration keys")
    if any(not v for v in variants):
        raise ValueError(f"invalid variants={variants!r}: each variant sets at least one key")
    return [" ".join(f"{k}={_text(v)}" for k, v in flatten(variant)) for variant in variants]


def exclude_flags(exclude: Any) -> Optional[list[str]]:
    """``[(3.5, 0.1)]`` as ``--exclude`` takes it (``D:GAMMA``)."""
    if exclude is None:
        return None
    points = list(exclude) if _is_list(exclude) else None
    if points is None or not all(_is_list(p) and len(list(p)) == 2 for p in points):
        raise ValueError(f"invalid exclude={exclude!r}: a list of points (D, Gamma)")
    return [":".join(_text(v) for v in p) for p in points]
