"""What every deck model shares: its configuration and the way it reports cross-key problems."""

from __future__ import annotations

from pydantic import ConfigDict
from pydantic_core import PydanticCustomError

# extra="forbid": a misspelt key is an error, never silently ignored.
# strict=True: no silent coercion (true is not 1, "20" is not 20); quantity fields do their own parsing.
SECTION_CONFIG = ConfigDict(extra="forbid", frozen=True, strict=True, allow_inf_nan=False)

PROBLEMS_ERROR_TYPE = "deck_problems"


def raise_problems(problems: list[tuple[str, str]]) -> None:
    """Raise one error carrying every (dotted key relative to the model, reason) pair.

    A model validator can raise only one error; the deck loader expands this one into a
    message per problem, so checks spanning several keys report everything at once.
    """
    if problems:
        summary = "; ".join(f"{key}: {reason}" for key, reason in problems)
        raise PydanticCustomError(
            PROBLEMS_ERROR_TYPE, "{summary}", {"summary": summary, "problems": tuple(problems)}
        )


def value_error(reason: str, error_type: str = "deck_value") -> PydanticCustomError:
    """A validation error whose message is exactly ``reason`` (no "Value error," prefix)."""
    # The reason goes through the context, so braces in user text are never re-formatted.
    return PydanticCustomError(error_type, "{reason}", {"reason": reason})
