"""Every key of the case schema, read from the pydantic models: what `sphdem keys` prints, and
the "did you mean" of an unknown key. Works on any model class, so the schema can use it without
a cycle."""
from __future__ import annotations

import difflib
import re
import types
import typing
from dataclasses import dataclass

from pydantic import BaseModel

#: how alike an unknown key and a known one must be for "did you mean" (difflib's ratio)
CLOSE_MATCH_CUTOFF = 0.6
#: a unit is written at the end of a description, in brackets: "spacing [m]"
UNIT_PATTERN = re.compile(r"\[([^\[\]]+)\]")


@dataclass(frozen=True)
class KeyInfo:
    key: str          # section.name, or geometry.name (kind) for a geometry's key
    kind_of_value: str
    unit: str
    default: str
    description: str


def _is_model(tp) -> bool:
    return isinstance(tp, type) and issubclass(tp, BaseModel)


def _union_members(annotation) -> tuple:
    if typing.get_origin(annotation) in (typing.Union, types.UnionType):
        return typing.get_args(annotation)
    return ()


def section_variants(model: type[BaseModel], section: str) -> dict[str, type[BaseModel]]:
    """The models a section may be: one, or one per geometry kind (a tagged union), keyed by the
    kind ('' for a plain section)."""
    annotation = model.model_fields[section].annotation
    members = [m for m in _union_members(annotation) if _is_model(m)]
    if not members:
        return {"": annotation} if _is_model(annotation) else {}
    return {m.model_fields["kind"].default: m for m in members}


def _value_kind(annotation) -> str:
    if typing.get_origin(annotation) is typing.Literal:
        return " | ".join(repr(a) if isinstance(a, str) else str(a)
                          for a in typing.get_args(annotation))
    members = _union_members(annotation)
    if members:
        return " or ".join(_value_kind(m) for m in members).replace("NoneType", "unset")
    name = getattr(annotation, "__name__", str(annotation))
    return {"float": "number", "int": "integer", "bool": "true | false", "str": "text"}.get(
        name, name)


def _default_text(value) -> str:
    if value is None:
        return "(derived)"
    if isinstance(value, BaseModel):
        return "(table)"
    if isinstance(value, bool):
        return "true" if value else "false"
    return repr(value) if isinstance(value, str) else str(value)


def key_rows(model: type[BaseModel], section: str | None = None) -> list[KeyInfo]:
    """Every key of `model` (the Case), or of one section, with its value kind, unit, default and
    description. Raises KeyError naming the sections for an unknown section."""
    sections = list(model.model_fields)
    if section is not None and section not in sections:
        raise KeyError(f"unknown section '{section}': one of {', '.join(sections)}")
    rows = []
    for name in [section] if section else sections:
        for kind, variant in section_variants(model, name).items():
            for key, field in variant.model_fields.items():
                if kind and key == "kind":
                    continue
                description = field.description or ""
                unit = UNIT_PATTERN.findall(description)
                label = f"{name}.{key}" + (f" ({kind})" if kind else "")
                rows.append(KeyInfo(label, _value_kind(field.annotation),
                                    unit[-1] if unit else "", _default_text(field.default),
                                    description))
    return rows


def known_keys(model: type[BaseModel], location: tuple) -> list[str]:
    """The keys allowed beside the one at `location` (a pydantic error location: section,
    [geometry kind,] key)."""
    if len(location) == 1:
        return list(model.model_fields)
    variants = section_variants(model, str(location[0]))
    if len(location) >= 3 and location[1] in variants:
        return list(variants[location[1]].model_fields)
    if "" in variants:
        return list(variants[""].model_fields)
    return sorted({k for v in variants.values() for k in v.model_fields})


def did_you_mean(model: type[BaseModel], location: tuple) -> list[str]:
    """The known keys closest to the unknown key at the end of `location`, best first."""
    return difflib.get_close_matches(str(location[-1]), known_keys(model, location), n=3,
                                     cutoff=CLOSE_MATCH_CUTOFF)
