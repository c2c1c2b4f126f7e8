"""The JSON Schema of a deck, as TOML editors use it (``#:schema`` comment) and users read it."""

from typing import Any

from fragdem.deck.models import Deck
from fragdem.deck.units import unit_note


def deck_json_schema() -> dict[str, Any]:
    """JSON Schema (draft 2020-12) of the whole deck.

    Two adjustments to ``Deck.model_json_schema()``: TOML has no null, so the "or null" of
    optional keys is dropped (an omitted key means "not given"); and the description of
    every quantity says its SI unit and how to write units.
    """
    schema = Deck.model_json_schema()
    _adjust(schema)
    return {"$schema": "https://json-schema.org/draft/2020-12/schema", **schema}


def _adjust(node: Any) -> None:
    if isinstance(node, list):
        for item in node:
            _adjust(item)
        return
    if not isinstance(node, dict):
        return
    for value in node.values():
        _adjust(value)
    variants = node.get("anyOf")
    if variants is not None and {"type": "null"} in variants:
        variants.remove({"type": "null"})
        if len(variants) == 1:
            del node["anyOf"]
            node.update({key: value for key, value in variants[0].items() if key not in node})
        if node.get("default", ...) is None:
            del node["default"]
    if "x-unit" in node and "description" in node:
        node["description"] += " " + unit_note(node["x-unit"])
