"""The mission file reference as Markdown, from a pydantic model's JSON schema and the prose of
mission_fields.yaml: types, units, ranges and defaults come from the model, so the page says
what the code checks; a field without prose, or prose for no field, is an error."""

from __future__ import annotations

from collections.abc import Iterator, Mapping
from typing import Any

# the unit a key's name ends with (longest first: `speed_m_s` is m/s, not s)
UNITS = (("_m_s", "m/s"), ("_percent", "%"), ("_deg", "degrees"), ("_m", "m"), ("_s", "s"))

Schema = Mapping[str, Any]


class ReferenceError(ValueError):
    """The models and the prose disagree about which fields exist."""


def unit_of(key: str) -> str:
    return next((unit for suffix, unit in UNITS if key.endswith(suffix) or key == suffix[1:]), "")


def _number(x: float) -> str:
    return str(int(x)) if float(x).is_integer() else repr(x)


def _resolve(node: Schema, defs: Schema) -> Schema:
    while "$ref" in node:
        node = defs[node["$ref"].rsplit("/", 1)[1]]
    return node


def _without_null(node: Schema) -> tuple[Schema, bool]:
    """The schema with `null` taken out of an anyOf, and whether it was there."""
    options = node.get("anyOf")
    if options is None:
        return node, False
    rest = [o for o in options if o.get("type") != "null"]
    if len(rest) == 1:
        return {**{k: v for k, v in node.items() if k != "anyOf"}, **rest[0]}, len(rest) < len(options)
    return node, False


def _is_object(node: Schema, defs: Schema) -> bool:
    return _resolve(node, defs).get("type") == "object"


def _type(node: Schema, defs: Schema, path: str) -> str:
    if "$ref" in node:
        return f"section, [below](#{anchor(path)})"
    if "enum" in node:
        return "one of " + ", ".join(f"`{v}`" for v in node["enum"])
    kind = node.get("type")
    if kind == "array":
        if "prefixItems" in node:
            return "[" + ", ".join(_type(i, defs, path) for i in node["prefixItems"]) + "]"
        items = node.get("items", {})
        if _is_object(items, defs):
            return f"list of sections, [below](#{anchor(path + '[]')})"
        return "list of " + _type(items, defs, path)
    if kind == "boolean":
        return "true or false"
    return {"number": "number", "integer": "integer", "string": "text"}.get(str(kind), str(kind))


def _range(node: Schema) -> list[str]:
    out = []
    if "minimum" in node:
        out.append(f">= {_number(node['minimum'])}")
    if "exclusiveMinimum" in node:
        out.append(f"> {_number(node['exclusiveMinimum'])}")
    if "maximum" in node:
        out.append(f"<= {_number(node['maximum'])}")
    return out


def _allowed(node: Schema, defs: Schema) -> str:
    parts = _range(node)
    if "minLength" in node:
        parts.append(f"length >= {node['minLength']}")
    if "maxLength" in node:
        parts.append(f"length <= {node['maxLength']}")
    if "pattern" in node:
        parts.append(f"matches `{node['pattern']}`")
    if node.get("type") == "array":
        if node.get("minItems") is not None and "prefixItems" not in node:
            parts.append(f"at least {node['minItems']}")
        if node.get("maxItems") is not None and "prefixItems" not in node:
            parts.append(f"at most {node['maxItems']}")
        inner = node.get("items", {})
        inner = inner.get("prefixItems", [inner])[0] if isinstance(inner, Mapping) else {}
        if (each := _range(inner)) and not _is_object(inner, defs):
            parts.append("each " + ", ".join(each))
    return ", ".join(parts)


def _default(prop: Schema, required: bool) -> str:
    if required:
        return "required"
    if "default" not in prop:
        return ""
    value = prop["default"]
    if value is None:
        return "none"
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, int | float):
        return _number(value)
    if isinstance(value, str):
        return f"`{value}`"
    if isinstance(value, list) and not value:
        return "`[]`"
    return "its keys' defaults"


def anchor(path: str) -> str:
    """The heading id mkdocs gives a section's `path` heading (toc's slugify of its text)."""
    return "".join(c for c in path.lower().replace(".", "").replace("[]", "") if c.isalnum() or c in "-_")


def _cell(text: str) -> str:
    """One table cell: one line, its pipes escaped outside code spans (Python-Markdown's tables
    split on no pipe inside backticks, and would show the backslash there)."""
    parts = " ".join(text.split()).split("`")
    return "`".join(p if i % 2 else p.replace("|", "\\|") for i, p in enumerate(parts))


def _sections(schema: Schema) -> Iterator[tuple[str, Schema]]:
    """(path, object schema) of the top level and of every nested section, depth first."""
    defs = schema.get("$defs", {})

    def walk(path: str, node: Schema) -> Iterator[tuple[str, Schema]]:
        yield path, node
        for key, prop in node.get("properties", {}).items():
            inner, _ = _without_null(prop)
            sub = f"{path}.{key}" if path else key
            if "$ref" in inner:
                yield from walk(sub, _resolve(inner, defs))
            elif inner.get("type") == "array" and _is_object(inner.get("items", {}), defs):
                yield from walk(sub + "[]", _resolve(inner["items"], defs))

    return walk("", schema)


def field_paths(schema: Schema) -> list[str]:
    """Every key of a mission file, as a dotted path (`[]`: an item of a list)."""
    return [f"{path}.{key}" if path else key
            for path, node in _sections(schema) for key in node.get("properties", {})]


def check_prose(schema: Schema, meanings: Mapping[str, str]) -> None:
    fields = field_paths(schema)
    missing = [p for p in fields if not str(meanings.get(p) or "").strip()]
    unknown = sorted(set(meanings) - set(fields))
    problems = [f"no prose for {p}" for p in missing] + [f"prose for {p}, which is no field" for p in unknown]
    if problems:
        raise ReferenceError("mission reference: " + "; ".join(problems) + " (docs/mission_fields.yaml)")


def mission_reference(schema: Schema, meanings: Mapping[str, str], model_name: str) -> str:
    """The whole page: one table per section, every field with its type, unit, range, default
    and meaning."""
    check_prose(schema, meanings)
    defs = schema.get("$defs", {})
    lines = [
        "# Mission file reference",
        "",
        f"Generated when the site is built, from `{model_name}` (the types, units, ranges and",
        "defaults the code checks) and `docs/mission_fields.yaml` (what each key means). How",
        "a file is checked, its frame and its limits: [Mission file](mission-file.md).",
        "Units come from the key's name: `_m` metres, `_s` seconds, `_m_s` m/s, `_deg` degrees,",
        "`_percent` percent. Every number must be finite; `true` or a quoted `\"5\"` is no number.",
    ]
    for path, node in _sections(schema):
        lines += ["", f"## `{path}`" if path else "## Top level", ""]
        if path:
            lines += [_cell(meanings[path.removesuffix("[]")]), ""]
        lines += ["| key | type | unit | allowed | default | meaning |", "|---|---|---|---|---|---|"]
        required = set(node.get("required", ()))
        for key, prop in node.get("properties", {}).items():
            full = f"{path}.{key}" if path else key
            inner, nullable = _without_null(prop)
            kind = _type(inner, defs, full) + (", or none" if nullable else "")
            cells = [f"`{full}`", kind, unit_of(key), _allowed(inner, defs), _default(prop, key in required),
                     meanings[full]]
            lines.append("| " + " | ".join(_cell(c) for c in cells) + " |")
    return "\n".join(lines) + "\n"
