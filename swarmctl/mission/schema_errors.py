"""The "(what is allowed)" half of a schema problem line, from a pydantic error and the models.

pydantic names only the bound that was crossed; the line gives the field's whole range, read
from the model that declares it, so `range_m: 1.0e+300` says ">= 0.1 and <= 10000".
"""

from __future__ import annotations

import difflib
import re
from collections.abc import Sequence
from typing import Any

from pydantic import BaseModel

__all__ = ["allowed_for", "clean_message"]

_EXP_RE = re.compile(r"^[-+]?[0-9]+[eE][-+]?[0-9]+$")


def allowed_for(root: Any, error: dict[str, Any], loc: tuple[Any, ...]) -> str:
    """The "(what is allowed)" part of the problem line for one pydantic error at `loc`."""
    model_fields = _fields_at(root, loc) if error["type"] == "extra_forbidden" else None
    kind: str = error["type"]
    ctx = error.get("ctx") or {}
    if kind == "missing":
        return "required"
    if kind == "extra_forbidden":
        if not model_fields:
            return "remove it"
        close = difflib.get_close_matches(str(loc[-1]), model_fields, n=1, cutoff=0.6) if loc else []
        hint = f"did you mean {close[0]}? " if close else ""
        return f"{hint}allowed keys: {', '.join(model_fields)}"
    if kind == "float_type" and isinstance(error.get("input"), str) and _EXP_RE.match(error["input"]):
        # YAML 1.1 reads 1e5 (no dot) as text, a trap for anyone who writes numbers like Python
        return "a finite number; YAML reads an exponent without a dot as text: write 1.0e+5, not 1e5"
    if kind in ("float_parsing", "float_type", "finite_number"):
        return "a finite number"
    if kind in ("int_parsing", "int_type", "int_from_float"):
        return "a whole number"
    if kind in ("string_type",):
        return "a string"
    if kind in ("bool_parsing", "bool_type"):
        return "true or false"
    if kind in ("greater_than", "greater_than_equal", "less_than_equal"):
        return _range_at(root, loc) or f"{ctx}"
    if kind == "too_long":
        return f"at most {ctx.get('max_length')} items"
    if kind == "literal_error":
        return f"one of {ctx.get('expected')}"
    if kind == "string_pattern_mismatch":
        return f"must match {ctx.get('pattern')}"
    if kind == "too_short" and (ctx.get("min_length") or 0) > 1:
        return f"at least {ctx['min_length']} items"
    if kind in ("too_short", "string_too_short"):
        return "must not be empty"
    if kind in ("model_type", "model_attributes_type", "dict_type"):
        return "a mapping of keys"
    if kind in ("tuple_type", "list_type"):
        return "a list"
    if kind == "value_error":
        return "see docs/mission-reference.md"
    return kind


def _num(v: float) -> str:
    return str(int(v)) if float(v).is_integer() else str(v)


def _range_at(root: Any, loc: tuple[Any, ...]) -> str | None:
    """The whole allowed range of the number at `loc` (pydantic's error names only the bound
    that was crossed): ">= 0.1 and <= 10000"."""
    model: Any = root
    field: Any = None
    for part in loc:
        if isinstance(part, int):
            continue
        if model is None or part not in model.model_fields:
            return None
        field = model.model_fields[part]
        model = _model_of(field.annotation)
    if field is None:
        return None
    bounds = _bounds(field.metadata) or _bounds_in(field.annotation)
    return bounds


def _bounds(metadata: Sequence[Any]) -> str | None:
    parts = []
    for m in metadata:
        nested = getattr(m, "metadata", None)  # a FieldInfo inside Annotated keeps its bounds there
        if isinstance(nested, list):
            found = _bounds(nested)
            if found:
                parts.append(found)
            continue
        for attr, op in (("gt", ">"), ("ge", ">="), ("lt", "<"), ("le", "<=")):
            value = getattr(m, attr, None)
            if isinstance(value, int | float) and not isinstance(value, bool):
                parts.append(f"{op} {_num(value)}")
    return " and ".join(parts) or None


def _bounds_in(annotation: Any) -> str | None:
    """Bounds on a number inside a container type (the polygon's coordinates)."""
    found = _bounds(getattr(annotation, "__metadata__", ()))
    if found:
        return found
    for arg in getattr(annotation, "__args__", ()) or ():
        found = _bounds_in(arg)
        if found:
            return found
    return None


def _fields_at(root: Any, loc: tuple[Any, ...]) -> list[str] | None:
    """The keys a model accepts at `loc`'s parent (for extra_forbidden hints)."""
    model: Any = root
    for part in loc[:-1]:
        if isinstance(part, int):
            continue
        field = model.model_fields.get(part)
        if field is None:
            return None
        model = _model_of(field.annotation)
        if model is None:
            return None
    return list(model.model_fields)


def _model_of(annotation: Any) -> Any:
    if isinstance(annotation, type) and issubclass(annotation, BaseModel):
        return annotation
    for arg in getattr(annotation, "__args__", ()) or ():
        found = _model_of(arg)
        if found is not None:
            return found
    return None


def clean_message(msg: str) -> str:
    return msg.removeprefix("Value error, ")
