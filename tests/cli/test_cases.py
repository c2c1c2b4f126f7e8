"""Every shipped deck in cases/ validates (``fragdem validate``: deck, mesh, model, time step)."""

import re

import pytest
from typer.testing import CliRunner

from fragdem.cli import app
from tests.conftest import CASE_DECKS

runner = CliRunner()


def test_the_cases_folder_holds_the_shipped_decks():
    names = {path.name for path in CASE_DECKS}
    assert {"indentation.toml", "indentation-elastic.toml", "indentation-viscoplastic.toml",
            "brazilian.toml", "file-mesh.toml", "ucs.toml"} <= names


@pytest.mark.parametrize("deck", CASE_DECKS, ids=[path.stem for path in CASE_DECKS])
def test_shipped_deck_validates(deck):
    """Exit status 0, "Deck is valid", and the summary names the governing time-step limit and
    a positive number of steps."""
    result = runner.invoke(app, ["validate", str(deck)])
    assert result.exit_code == 0, result.output
    text = " ".join(result.output.split())
    assert "Deck is valid." in text
    assert re.search(r"governed by (eq2[167]|contact)", text), text
    steps = re.search(r"Steps: (\d+) to t =", text)
    assert steps and int(steps.group(1)) > 0
