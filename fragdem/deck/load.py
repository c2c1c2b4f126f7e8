"""Read a TOML deck, apply ``--set`` overrides and validate it into a ``Deck``.

Every problem found is collected into one ``DeckError``; nothing here lets a Python
traceback reach the user.
"""

import re
import tomllib
from pathlib import Path
from typing import Any, Sequence

from pydantic import ValidationError

from fragdem.deck.errors import DeckError, format_validation_errors
from fragdem.deck.models import Deck

_TOML_POSITION = re.compile(r"\s*\(at line (\d+), column (\d+)\)$")


def load_deck(path: str | Path, overrides: Sequence[str] = ()) -> Deck:
    """Load, override and validate the deck at ``path``.

    ``overrides`` are ``dotted.key=value`` strings; the value is read as a TOML value if it
    parses as one (``0.1``, ``"a"``, ``{ law = "constant", value = "1 MPa" }``), otherwise as
    a plain string (``3500 MPa``). A relative ``mesh.file`` is taken from the deck's folder.
    Raises DeckError listing every problem.
    """
    path = Path(path)
    data = parse_toml(read_deck_text(path))
    errors = apply_overrides(data, overrides)
    try:
        deck = Deck.model_validate(data, context={"deck_dir": path.parent.absolute()})
    except ValidationError as error:
        errors += format_validation_errors(error, data, Deck)
    if errors:
        raise DeckError(errors)
    return deck


def read_deck_text(path: Path) -> str:
    """The text of the deck file (UTF-8, an optional byte-order mark dropped)."""
    if path.is_dir():
        raise DeckError([f"{path} is a directory, not a deck file"])
    try:
        raw = path.read_bytes()
    except FileNotFoundError:
        raise DeckError([f"deck file not found: {path}"]) from None
    except OSError as error:
        raise DeckError([f"cannot read {path}: {error.strerror}"]) from None
    try:
        text = raw.decode("utf-8-sig")
    except UnicodeDecodeError as error:
        before = raw[: error.start]
        line, column = before.count(b"\n") + 1, error.start - (before.rfind(b"\n") + 1) + 1
        raise DeckError([
            f"{path} is not UTF-8 text: byte 0x{raw[error.start]:02x} at line {line}, column {column}; "
            "save the deck as UTF-8"
        ]) from None
    if not text.strip():
        raise DeckError([f"{path} is empty; a deck needs [geometry], [mesh], [material] and [solver]"])
    return text


def parse_toml(text: str) -> dict[str, Any]:
    """The TOML document as nested dicts; a syntax error is reported with its line and column."""
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as error:
        raise DeckError([_syntax_error_message(str(error), text.splitlines())]) from None


def _syntax_error_message(message: str, lines: list[str]) -> str:
    match = _TOML_POSITION.search(message)
    if match is None:  # tomllib says "(at end of document)"
        reason = message.replace(" (at end of document)", "")
        return f"TOML syntax error at the end of the file (line {len(lines)}): {reason}"
    line, column = int(match.group(1)), int(match.group(2))
    source = lines[line - 1].strip() if line <= len(lines) else ""
    return (
        f"TOML syntax error at line {line}, column {column}: {message[: match.start()]}; "
        f"the line reads: {source}"
    )


def apply_overrides(data: dict[str, Any], overrides: Sequence[str]) -> list[str]:
    """Set each ``dotted.key=value`` in ``data`` (creating tables as needed); returns the errors."""
    errors = []
    for override in overrides:
        dotted, equals, text = override.partition("=")
        keys = [key.strip() for key in dotted.split(".")]
        if not equals or not all(keys):
            errors.append(f'--set "{override}": expected dotted.key=value, e.g. --set solver.end_time=0.1')
            continue
        table = data
        for depth, key in enumerate(keys[:-1]):
            table = table.setdefault(key, {})
            if not isinstance(table, dict):
                where = ".".join(keys[: depth + 1])
                errors.append(
                    f'--set "{override}": {where} is a value, not a table, so it has no key {keys[depth + 1]}'
                )
                break
        else:
            table[keys[-1]] = override_value(text.strip())
    return errors


def override_value(text: str) -> Any:
    """``text`` read as a TOML value if it is one, else the text itself."""
    try:
        document = tomllib.loads(f"v = {text}")
    except tomllib.TOMLDecodeError:
        return text
    return document["v"] if list(document) == ["v"] else text
