"""Every command's --help (and -h) gives examples and the exit codes it can return, flags
show no <bool>, and ``fragdem --version`` prints the installed version."""

import inspect
import os
import re
import signal
import time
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
    assert ("3 interrupted by Ctrl-C or SIGTERM" in text) == (command in ("run", "sweep"))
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


def _exit_codes(command: str) -> set[int]:
    """The exit codes a command's own code raises: 1 for each failure it reports (``_fail``,
    also through ``_load_model``) and every ``typer.Exit(code=N)``."""
    callback = next(c.callback for c in app.registered_commands if (c.name or c.callback.__name__) == command)
    source = inspect.getsource(callback)
    return {int(code) for code in re.findall(r"Exit\(code=(\d+)\)", source)} | ({1} if re.search(r"\b_(fail|load_model)\(", source) else set())


@pytest.mark.parametrize("command", COMMANDS)
def test_help_lists_every_exit_code_the_command_raises(command):
    text = " ".join(runner.invoke(app, [command, "--help"]).output.split())
    codes = _exit_codes(command)
    assert codes, command                   # every command reports failures
    for code in codes | {0, 2}:
        assert re.search(rf"Exit codes:.*\b{code} \w", text), (command, code, text)


def test_an_interrupted_sweep_exits_3_and_says_how_to_finish_it(tmp_path, monkeypatch, small_deck):
    """Ctrl-C while the sweep waits for its members: exit 3, the sweep.csv to look at and the
    same command to finish it (not click's bare "Aborted!" with exit 1)."""
    import fragdem.sweep

    def interrupted(*args, **kwargs):
        raise KeyboardInterrupt

    monkeypatch.setattr(fragdem.sweep, "run_sweep", interrupted)
    result = runner.invoke(app, ["sweep", str(small_deck), "--seeds", "1-2", "--out", str(tmp_path / "sw"),
                                 "--quiet"])
    assert result.exit_code == 3, result.output
    text = " ".join(result.output.split())
    assert f"Sweep interrupted: {tmp_path / 'sw' / 'sweep.csv'} lists the members that finished; run the same " \
           "command again to finish the sweep" in text
    assert "Aborted" not in text


def test_sigterm_stops_a_sweep_as_ctrl_c_does(tmp_path, monkeypatch, small_deck):
    """SIGTERM (a batch system's stop) while the sweep waits: the same exit 3, and the
    previous SIGTERM handler is back afterwards."""
    import fragdem.sweep

    def waiting(*args, **kwargs):
        os.kill(os.getpid(), signal.SIGTERM)
        time.sleep(30)                      # the handler interrupts the wait
        raise AssertionError("SIGTERM did not stop the sweep")

    monkeypatch.setattr(fragdem.sweep, "run_sweep", waiting)
    before = signal.getsignal(signal.SIGTERM)
    result = runner.invoke(app, ["sweep", str(small_deck), "--out", str(tmp_path / "sw"), "--quiet"])
    assert result.exit_code == 3, result.output
    assert "Sweep interrupted" in result.output
    assert signal.getsignal(signal.SIGTERM) is before
