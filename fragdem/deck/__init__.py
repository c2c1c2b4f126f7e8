"""The deck (input-file) layer: the only code that reads TOML.

``load_deck`` turns a TOML file into a validated, frozen ``Deck`` whose quantities are SI
floats (angles in radians), or raises ``DeckError`` listing every problem.
"""

from fragdem.deck.errors import DeckError
from fragdem.deck.load import load_deck
from fragdem.deck.models import Deck
from fragdem.deck.resolve import resolved_deck_dict, unused_keys
from fragdem.deck.schema import deck_json_schema

__all__ = ["Deck", "DeckError", "deck_json_schema", "load_deck", "resolved_deck_dict", "unused_keys"]
