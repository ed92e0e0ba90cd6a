"""One error for a bad config: pydantic's first complaint becomes a `ConfigError` that names
the dotted key (``robots[1].marker_id``), the bad value and what is valid.

Validators raise `Below` when the culprit lies under the value they check (a list validator
blaming one entry), and `ConfigError` for a key elsewhere in the file; any other ValueError
blames the value validated."""
from __future__ import annotations

import dataclasses
import typing

from pydantic import ValidationError

from mitotiani.control.errors import ConfigError

__all__ = ["NOT_A_KEY", "Below", "ConfigError", "dotted", "from_validation_error"]

# Field metadata of a model field that the file cannot set (ExperimentConfig.source).
NOT_A_KEY = "not_a_key"
_EXPECTED = {"float_type": "a number", "int_type": "an integer", "bool_type": "true or false",
             "string_type": "a string", "tuple_type": "a list", "list_type": "a list",
             "dict_type": "a table", "dataclass_type": "a table", "dataclass_args_type": "a table"}
_UNKNOWN = ("unexpected_keyword_argument", "extra_forbidden")
_BOUNDS = {"greater_than": (">", "gt"), "greater_than_equal": (">=", "ge"),
           "less_than": ("<", "lt"), "less_than_equal": ("<=", "le")}


class Below(ValueError):
    """A fault at `key` below the value being validated ("[2].name", "offsets")."""

    def __init__(self, key: str, reason: str):
        super().__init__(reason)
        self.key = key


def dotted(loc: tuple) -> str:
    """("robots", 1, "name") -> "robots[1].name"."""
    out = ""
    for part in loc:
        out += f"[{part}]" if isinstance(part, int) else (f".{part}" if out else str(part))
    return out


def _keys_at(root: type, loc: tuple) -> list[str]:
    """The keys the model allows in the table at `loc` (for an unknown-key error)."""
    cls = root
    for part in loc:
        if isinstance(part, str):
            cls = _dataclass_in(cls.__pydantic_fields__[part].annotation)
            if cls is None:
                return []
    return [f.name for f in dataclasses.fields(cls) if not f.metadata.get(NOT_A_KEY)]


def _dataclass_in(annotation) -> type | None:
    if dataclasses.is_dataclass(annotation):
        return annotation
    return next((c for c in map(_dataclass_in, typing.get_args(annotation)) if c), None)


def _reason(err: dict, root: type, loc: tuple) -> str:
    kind, ctx, got = err["type"], err.get("ctx", {}), err.get("input")
    if kind == "value_error":
        return str(ctx["error"])
    if kind in _UNKNOWN:
        return f"unknown key (allowed: {', '.join(_keys_at(root, loc[:-1]))})"
    if kind == "missing":
        return "missing: this key is required"
    if kind in _EXPECTED:
        return f"expected {_EXPECTED[kind]}, got {got!r}"
    if kind == "literal_error":
        return f"unknown value {got!r} (choose one of: {ctx['expected']})"
    if kind in _BOUNDS:
        op, name = _BOUNDS[kind]
        return f"must be {op} {ctx[name]:g}, got {got!r}"
    if kind == "finite_number":
        return f"must be finite, got {got!r}"
    if kind == "string_too_short":
        return f"expected a non-empty string, got {got!r}"
    if kind in ("too_short", "too_long"):
        size = ctx.get("min_length") if kind == "too_short" else ctx.get("max_length")
        return f"expected {'at least' if kind == 'too_short' else 'at most'} {size} " \
               f"entries, got {ctx.get('actual_length')}"
    return f"{err['msg']}, got {got!r}"


def from_validation_error(exc: ValidationError, root: type, source: str) -> ConfigError:
    """The first of pydantic's errors (in the order of the file's sections) as a ConfigError;
    an unknown key in the same table goes first, as a misspelling explains a missing key."""
    errors = exc.errors()
    err = next((e for e in errors if e["type"] in _UNKNOWN
                and tuple(e["loc"][:-1]) == tuple(errors[0]["loc"][:-1])), errors[0])
    loc, cause = tuple(err["loc"]), err.get("ctx", {}).get("error")
    if isinstance(cause, ConfigError):
        return ConfigError(cause.key, cause.reason, source)
    if loc and loc[-1] == "[key]":                   # a key of a free-form table
        return ConfigError(dotted(loc[:-1]), "unknown key (allowed: "
                           f"{err.get('ctx', {}).get('expected')})", source)
    key = dotted(loc)
    if isinstance(cause, Below):
        key = f"{key}{cause.key}" if cause.key.startswith("[") or not key \
            else f"{key}.{cause.key}"
    return ConfigError(key or "<file>", _reason(err, root, loc), source)
