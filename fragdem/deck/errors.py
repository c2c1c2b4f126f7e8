"""Deck errors, and the translation of pydantic errors into one readable line per problem.

Each line reads ``dotted.path = <value as written>: <reason>`` (or ``dotted.path: <reason>``
when the key is missing), with the closest valid key for a misspelt one and a hint where
a common mistake is likely (a bare number for an angle is in radians).
"""

import difflib
import json
import math
import typing
from typing import Any, Literal, Optional

from pydantic import BaseModel, ValidationError
from pydantic.fields import FieldInfo

from fragdem.deck.base import PROBLEMS_ERROR_TYPE
from fragdem.deck.units import QuantityInfo

_ABSENT = object()
_BOUND_WORDS = {
    "greater_than": ("gt", "greater than"),
    "greater_than_equal": ("ge", "at least"),
    "less_than": ("lt", "less than"),
    "less_than_equal": ("le", "at most"),
}
_TYPE_REASONS = {
    "float_type": "must be a number",
    "int_type": "must be an integer",
    "string_type": "must be a string",
    "list_type": "must be an array",
    "tuple_type": "must be an array",
    "finite_number": "must be a finite number",
    "path_type": "must be a string (a file path)",
}


LIMIT_HINTS = {
    "output.frames": "each frame is a file of the run directory; a few hundred show any run smoothly",
    "output.history_points": "history.csv holds one row per point; 1000 (the default) resolve any curve",
    "output.checkpoint_frames": "it counts frames between checkpoints; 0 writes them only when the run is "
                                "stopped",
}
"""Why a count of the deck has an upper bound (appended to "must be at most ..."), by key."""


class DeckError(Exception):
    """A deck that cannot be used; ``errors`` holds one human-readable message per problem."""

    def __init__(self, errors: list[str]):
        self.errors = list(errors)
        super().__init__("\n".join(self.errors))


def show_value(value: Any) -> str:
    """``value`` written as in TOML, shortened if long."""
    if isinstance(value, bool):
        text = "true" if value else "false"
    elif isinstance(value, str):
        text = json.dumps(value, ensure_ascii=False)
    elif isinstance(value, dict):
        text = "{ " + ", ".join(f"{key} = {show_value(item)}" for key, item in value.items()) + " }"
    elif isinstance(value, (list, tuple)):
        text = "[" + ", ".join(show_value(item) for item in value) + "]"
    else:
        text = str(value)
    return text if len(text) <= 80 else text[:77] + "..."


def format_validation_errors(error: ValidationError, data: dict, root: type[BaseModel]) -> list[str]:
    """One message per problem in ``error``, raised by validating ``data`` as ``root``."""
    messages = []
    for item in error.errors():
        keys, field, parent = _walk(root, item["loc"])
        if item["type"] == PROBLEMS_ERROR_TYPE:
            for key, reason in item["ctx"]["problems"]:
                sub_keys = keys + key.split(".")
                messages.append(_line(sub_keys, _lookup(data, sub_keys), reason))
            continue
        raw = _lookup(data, keys)
        if item["type"] == "missing":
            raw = _ABSENT
        elif raw is _ABSENT:
            raw = item["input"]
        keys, raw, reason = _describe(item, keys, field, parent, raw)
        messages.append(_line(keys, raw, reason))
    return messages


def _line(keys: list, raw: Any, reason: str) -> str:
    path = "".join(f"[{key}]" if isinstance(key, int) else f".{key}" for key in keys).lstrip(".") or "deck"
    return f"{path}: {reason}" if raw is _ABSENT else f"{path} = {show_value(raw)}: {reason}"


def _describe(item: dict, keys: list, field: Optional[FieldInfo], parent, raw: Any) -> tuple[list, Any, str]:
    """(keys, value, reason) for one pydantic error; keys may move to a sub-key such as ``law``."""
    kind, ctx = item["type"], item.get("ctx", {})
    if kind == "missing":
        is_table = field is not None and _models_in(field.annotation)
        what = "section" if is_table and len(keys) == 1 else "key"
        return keys, raw, f"required {what} is missing"
    if kind == "extra_forbidden":
        shown = _ABSENT if isinstance(raw, dict) else raw  # a whole unknown table would be noise
        return keys, shown, _unknown_key_reason(str(keys[-1]), parent, is_section=len(keys) == 1)
    if kind in ("model_type", "model_attributes_type", "dict_type"):
        reason = "must be a table"
        if field is not None and len(_models_in(field.annotation)) > 1:
            reason += ', a size law such as { law = "constant", value = "3 MPa" }'
        return keys, raw, reason
    if kind in ("union_tag_invalid", "union_tag_not_found"):
        tags = list(_tagged_models(field.annotation)) if field is not None else []
        expected = ", ".join(f'"{tag}"' for tag in tags)
        if kind == "union_tag_not_found":
            return keys + ["law"], _ABSENT, f"required key is missing (one of {expected})"
        return keys + ["law"], ctx["tag"], f"must be one of {expected}" + _did_you_mean(ctx["tag"], tags)
    if kind == "literal_error" and field is not None:
        choices = _literal_choices(field.annotation)
        expected = ", ".join(show_value(choice) for choice in choices)
        return keys, raw, f"must be one of {expected}" + _did_you_mean(raw, choices)
    if kind in _BOUND_WORDS:
        reason = _bound_reason(kind, ctx, _quantity_info(field), raw)
        hint = LIMIT_HINTS.get(".".join(str(key) for key in keys)) if kind.startswith("less") else None
        return keys, raw, reason + (f" ({hint})" if hint else "")
    if kind == "too_short":
        return keys, raw, f"needs at least {ctx['min_length']} entries"
    return keys, raw, _TYPE_REASONS.get(kind, item["msg"])


def _bound_reason(kind: str, ctx: dict, quantity: Optional[QuantityInfo], raw: Any) -> str:
    key, words = _BOUND_WORDS[kind]
    limit = ctx[key]
    if quantity is None:
        return f"must be {words} {limit}" if isinstance(limit, int) else f"must be {words} {limit:g}"
    if quantity.unit != "rad":
        return f"must be {words} {limit:g} {quantity.unit}"
    reason = f"must be {words} {math.degrees(limit):.6g} deg ({limit:.6g} rad)"
    if isinstance(raw, (int, float)) and not isinstance(raw, bool):
        # The common mistake: degrees written as a bare number, which is read in radians.
        reason += (
            f"; a bare number is in radians ({raw} rad = {math.degrees(raw):.6g} deg): "
            f'write "{raw} deg" for degrees'
        )
    return reason


def _unknown_key_reason(key: str, parent: Optional[type[BaseModel]], is_section: bool) -> str:
    what = "unknown section" if is_section else "unknown key"
    names = list(parent.model_fields) if parent is not None else []
    close = difflib.get_close_matches(key, names, n=1)
    if close:
        return f"{what}; did you mean '{close[0]}'?"
    return f"{what}; valid keys here: {', '.join(names)}"


def _did_you_mean(value: Any, choices: list) -> str:
    close = difflib.get_close_matches(value, [str(c) for c in choices], n=1) if isinstance(value, str) else []
    return f"; did you mean {show_value(close[0])}?" if close else ""


def _walk(root: type[BaseModel], loc: tuple) -> tuple[list, Optional[FieldInfo], Optional[type[BaseModel]]]:
    """Follow a pydantic error location through the models.

    Returns the deck keys (union tags such as "inverse-area" dropped, list indices kept),
    the FieldInfo of the last key and the model that holds it.
    """
    keys: list = []
    model: Optional[type[BaseModel]] = root
    field, parent, tags = None, root, {}
    for item in loc:
        if isinstance(item, int):
            keys.append(item)
        elif item in tags:
            model, tags = tags[item], {}
        else:
            keys.append(item)
            parent = model
            field = model.model_fields.get(item) if model is not None else None
            models = _models_in(field.annotation) if field is not None else []
            model = models[0] if len(models) == 1 else None
            tags = _tagged_models(field.annotation) if len(models) > 1 else {}
    return keys, field, parent


def _lookup(data: Any, keys: list) -> Any:
    """The raw deck value at ``keys``, or _ABSENT."""
    for key in keys:
        if isinstance(data, dict) and key in data:
            data = data[key]
        elif isinstance(data, list) and isinstance(key, int) and 0 <= key < len(data):
            data = data[key]
        else:
            return _ABSENT
    return data


def _models_in(annotation: Any) -> list[type[BaseModel]]:
    """The pydantic models an annotation can hold (through Optional, Union and Annotated)."""
    if isinstance(annotation, type) and issubclass(annotation, BaseModel):
        return [annotation]
    return [model for arg in typing.get_args(annotation) for model in _models_in(arg)]


def _tagged_models(annotation: Any) -> dict[str, type[BaseModel]]:
    """{law tag: model} for a discriminated union of size laws."""
    models = _models_in(annotation)
    return {_literal_choices(model.model_fields["law"].annotation)[0]: model for model in models}


def _literal_choices(annotation: Any) -> list:
    if typing.get_origin(annotation) is Literal:
        return list(typing.get_args(annotation))
    return [choice for arg in typing.get_args(annotation) for choice in _literal_choices(arg)]


def _quantity_info(field: Optional[FieldInfo]) -> Optional[QuantityInfo]:
    """The unit marker of a quantity field, if it is one."""
    if field is None:
        return None
    pending = [*field.metadata, field.annotation]
    while pending:
        item = pending.pop()
        if isinstance(item, QuantityInfo):
            return item
        pending.extend(typing.get_args(item))
    return None
