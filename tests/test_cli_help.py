"""Every command and option of the CLI has a help text, capitalised and ended alike."""

import click
import pytest
from click.testing import CliRunner

from softfall.cli import main


def _commands():
    return sorted(main.commands.items())


@pytest.mark.parametrize(("name", "command"), _commands(), ids=[n for n, _ in _commands()])
def test_command_and_option_help_is_complete(name, command):
    assert command.help and command.help[0].isupper() and command.help.rstrip().endswith(".")
    short = command.get_short_help_str(limit=45)
    assert not short.endswith("..."), f"{name}: the command list cuts its summary: {short}"
    for parameter in command.params:
        if isinstance(parameter, click.Option):
            text = parameter.help or ""
            assert text[:1].isupper() and text.rstrip().endswith("."), (
                f"{name} {parameter.opts[0]}: help {text!r}")


def test_top_level_help_lists_every_command_in_full():
    output = CliRunner().invoke(main, ["--help"]).output
    for name, command in _commands():
        assert f"{name} " in output and command.get_short_help_str(limit=45) in output
