"""Validated, keyword-only parameter objects: each default and bound is declared once, on the
field, and shared by the Python API and the TOML configuration.

A :class:`Settings` built in Python reports a bad value as a :class:`ParameterError` that names
the field (``viscosity must be > 0 (got -1.0)``); inside a configuration file the same field is
reported against its key by :mod:`activeshell.io.config` in the same words
(``material.viscosity: must be > 0 (got -1.0)``).
"""

from __future__ import annotations

import re
import types
import typing
from enum import Enum
from typing import ClassVar, Literal

from pydantic import BaseModel, ConfigDict, ValidationError, field_validator

from activeshell.errors import ParameterError
from activeshell.formula import QUOTED, quoted

_BOUNDS = {"greater_than": (">", "gt"), "greater_than_equal": (">=", "ge"),
           "less_than": ("<", "lt"), "less_than_equal": ("<=", "le")}


class Settings(BaseModel):
    """Base of every parameter object: unknown names and numbers written as strings are
    rejected, floats must be finite, and the object is immutable."""

    model_config = ConfigDict(extra="forbid", frozen=True, allow_inf_nan=False)
    #: put before the field names in messages (``activity.`` for ``activity.width``)
    error_prefix: ClassVar[str] = ""

    def __init__(self, **data) -> None:
        try:
            super().__init__(**data)
        except ValidationError as exc:
            prefix = type(self).error_prefix
            raise ParameterError("; ".join(
                describe_error(e, prefix + ".".join(str(p) for p in e["loc"]) if e["loc"]
                               else None) for e in exc.errors())) from None

    # validation inside a larger model (a configuration section) must not go through this
    # __init__: it would turn the section's errors into one ParameterError without their keys
    __init__.__pydantic_base_init__ = True  # type: ignore[attr-defined]

    @field_validator("*", mode="before")
    @classmethod
    def _no_numbers_as_strings(cls, value, info):
        """Strict types: ``dt = "0.05"`` is a string, not a number (TOML says so)."""
        annotation = cls.model_fields[info.field_name].annotation
        if isinstance(value, str) and not accepts_str(annotation):
            raise ValueError(f"must be a number, not the string {quoted(value)} (write it without "
                             "quotes)")
        if isinstance(value, (list, tuple)) and any(isinstance(v, str) for v in value) and \
                not accepts_str(annotation, items=True):
            raise ValueError(f"must be a list of numbers, got {plain(list(value))} (write the "
                             "numbers without quotes)")
        return value


def describe_error(err: dict, name: str | None = None) -> str:
    """One pydantic error as a sentence naming the parameter: ``width must be > 0 (got 0)``.
    A configuration file words the same :func:`problem` after its key path instead."""
    name = name or ".".join(str(p) for p in err["loc"]) or "value"
    if err["type"] == "extra_forbidden":
        return f"unknown setting {name!r}"
    if err["type"] == "value_error" and not err["loc"]:
        return problem(err)  # a rule between several parameters: its message names them
    return f"{name} {problem(err)}"


def problem(err: dict) -> str:
    """What is wrong with a value, worded once for the Python API and the configuration file
    (``must be > 0 (got -0.1)``); the caller puts the parameter's name, or the key path, in
    front. The value given is shown unless the message already shows it."""
    kind, ctx = err["type"], err.get("ctx", {})
    if kind in _BOUNDS:
        op, key = _BOUNDS[kind]
        bound = ctx[key]
        if isinstance(bound, float) and bound.is_integer():
            bound = int(bound)  # as a person writes it: > 0, not > 0.0
        text = f"must be {op} {bound}"
    elif kind == "finite_number":
        text = "must be a finite number"
    elif kind in ("enum", "literal_error"):
        choices = re.split(r", | or ", str(ctx.get("expected", "")))
        text = f"must be one of {', '.join(c.strip(chr(39)) for c in choices)}"
    else:
        text = err["msg"].removeprefix("Value error, ").replace("Input should be", "must be")
    shown = any(s in text for s in ("(got", ", got ", "not the string"))
    if isinstance(err.get("input"), str):   # a formula's own message quotes it already
        shown = shown or quoted(err["input"]) in text
    if "input" in err and not isinstance(err["input"], dict) and not shown:
        text += f" (got {plain(err['input'])})"
    return text


def plain(value) -> str:
    """A value as the user wrote it (no numpy reprs such as np.int64(0)), cut short when it
    is long (:func:`~activeshell.formula.quoted`: a message never echoes 100 kB)."""
    if hasattr(value, "item") and not isinstance(value, (list, tuple, dict, str)):
        value = value.item()
    if isinstance(value, str):
        return quoted(value)
    text = repr(value)
    return text if len(text) <= QUOTED else f"{text[:QUOTED]}... ({len(text)} characters)"


def accepts_str(annotation, items: bool = False) -> bool:
    """Whether a type admits strings (str, an enumeration or Literal of strings, or a union
    with one); with ``items``, whether the items of a list or tuple type do."""

    def admits(tp) -> bool:
        origin = typing.get_origin(tp)
        if items and origin in (list, tuple):
            return any(admits_scalar(a) for a in typing.get_args(tp))
        if origin in (typing.Union, types.UnionType):
            return any(admits(a) for a in typing.get_args(tp))
        return not items and admits_scalar(tp)

    def admits_scalar(tp) -> bool:
        if tp is str or (isinstance(tp, type) and issubclass(tp, Enum)):
            return True
        origin = typing.get_origin(tp)
        if origin is Literal:
            return any(isinstance(a, str) for a in typing.get_args(tp))
        if origin in (typing.Union, types.UnionType):
            return any(admits_scalar(a) for a in typing.get_args(tp))
        return False

    return admits(annotation)
