"""The committed deck schema is the one the code generates, and ``fragdem schema`` prints it."""

import json
from pathlib import Path

from typer.testing import CliRunner

from fragdem.cli import app
from fragdem.deck import deck_json_schema

SCHEMA_FILE = Path(__file__).resolve().parents[2] / "schemas" / "deck.schema.json"


def test_committed_schema_is_up_to_date():
    expected = json.dumps(deck_json_schema(), indent=2, sort_keys=True) + "\n"
    assert SCHEMA_FILE.read_text(encoding="utf-8") == expected, (
        "schemas/deck.schema.json is stale: regenerate with `fragdem schema --out schemas/deck.schema.json`"
    )


def test_schema_command_prints_the_schema():
    result = CliRunner().invoke(app, ["schema"])
    assert result.exit_code == 0, result.output
    assert json.loads(result.output) == deck_json_schema()


def test_schema_command_writes_a_file(tmp_path):
    out = tmp_path / "deck.schema.json"
    result = CliRunner().invoke(app, ["schema", "--out", str(out)])
    assert result.exit_code == 0, result.output
    assert json.loads(out.read_text(encoding="utf-8")) == deck_json_schema()


def test_schema_to_an_unwritable_path_is_one_clear_message(tmp_path):
    """The exit code 1 `fragdem schema --help` lists: a path that cannot be written (here a
    folder that does not exist) is named, with no traceback."""
    target = tmp_path / "missing" / "deck.schema.json"
    result = CliRunner().invoke(app, ["schema", "--out", str(target)])
    assert result.exit_code == 1, result.output
    text = " ".join(result.output.split())
    assert f"Cannot write the schema: - --out {target}: No such file or directory; give a writable file path" in text
    assert result.exception is None or isinstance(result.exception, SystemExit)
