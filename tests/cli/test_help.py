"""Every command's --help (and -h) gives examples and the exit codes, flags show no <bool>,
and ``fragdem --version`` prints the installed version."""

from importlib.metadata import version

import pytest
from typer.testing import CliRunner

from fragdem.cli import app

runner = CliRunner()
COMMANDS = [command.name or command.callback.__name__ for command in app.registered_commands]


def test_all_commands_are_covered():
    assert set(COMMANDS) == {"validate", "schema", "run", "info", "sweep", "render", "plot"}


@pytest.mark.parametrize("flag", ["--help", "-h"])
@pytest.mark.parametrize("command", COMMANDS)
def test_command_help_has_examples_and_exit_codes(command, flag):
    result = runner.invoke(app, [command, flag])
    assert result.exit_code == 0, result.output
    text = " ".join(result.output.split())
    assert "Examples:" in text
    assert f"$ fragdem {command} " in text
    assert "Exit codes: 0 success, 1 user error (" in text and "2 usage error" in text
    assert ("3 interrupted by Ctrl-C or SIGTERM" in text) == (command == "run")
    assert "<bool>" not in text
    assert "-h" in text                  # the alias is listed with --help


def test_flags_take_no_metavar_but_values_keep_theirs():
    text = runner.invoke(app, ["run", "--help"]).output
    overwrite = next(line for line in text.splitlines() if "--overwrite" in line)
    assert "<" not in overwrite
    out = next(line for line in text.splitlines() if "--out" in line)
    assert "<path>" in out


def test_top_level_help_and_version():
    result = runner.invoke(app, ["-h"])
    assert result.exit_code == 0 and "Examples:" in result.output and "<bool>" not in result.output
    result = runner.invoke(app, ["--version"])
    assert result.exit_code == 0
    assert result.output.strip() == f"fragdem {version('fragdem')}"
