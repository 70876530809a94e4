"""``--help`` is plain text that names each option's default and opens with what the command
does."""

from __future__ import annotations

import re

import pytest

from pilot.cli import build_parser, main
from pilot.domain import Flag

#: reStructuredText and Markdown markup that has no place in a terminal
MARKUP = re.compile(r"``|:(class|func|mod|data|meth):`|\*\*")


def _help(argv: list[str], capsys) -> str:
    with pytest.raises(SystemExit) as stop:
        main([*argv, "--help"])
    assert stop.value.code == 0
    return capsys.readouterr().out


def _commands() -> list[str]:
    parser = build_parser()
    sub = next(a for a in parser._actions if a.dest == "command")
    return list(sub.choices)


def test_pilot_help_is_plain_text_and_lists_every_command(capsys):
    text = _help([], capsys)
    assert not MARKUP.search(text), text
    for command in _commands():
        assert command in text


@pytest.mark.parametrize("command", _commands())
def test_each_command_help_is_plain_and_opens_with_its_purpose(command, capsys):
    text = _help([command], capsys)
    assert not MARKUP.search(text), text
    description = text.split("\n\n")[1]  # after the usage block
    assert not description.startswith(("options:", "positional arguments:")), text


def test_help_names_the_defaults_and_not_the_absent_ones(capsys):
    text = " ".join(_help(["evaluate"], capsys).split())
    assert re.search(r"Monte Carlo trials \[1 ≤ TRIALS ≤ \d+\] \(default: 100\)", text), text
    assert "trial i uses seed SEED + i [0 ≤ SEED ≤ 2^62 − 1] (default: 1000)" in text
    assert "(default: None)" not in text and "(default: False)" not in text
    assert "(default: [])" not in text


def _subparsers():
    parser = build_parser()
    sub = next(a for a in parser._actions if a.dest == "command")
    return sub.choices.items()


@pytest.mark.parametrize(("command", "parser"), _subparsers(), ids=lambda x: x
                         if isinstance(x, str) else "")
def test_every_numeric_flag_declares_its_domain_and_help_shows_it(command, parser, capsys):
    flags = [a for a in parser._actions if a.type in (int, float) or isinstance(a.type, Flag)]
    text = " ".join(_help([command], capsys).split())
    for action in flags:
        assert isinstance(action.type, Flag), f"pilot {command} {action.option_strings}"
        assert action.type.domain is not None, f"pilot {command} {action.option_strings}"
        assert f"[{action.type.domain.text(action.metavar or action.dest.upper())}]" in text
