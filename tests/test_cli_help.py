"""Every ``railvti`` subcommand is registered, listed by ``--help``, and its ``--help`` runs."""

from __future__ import annotations

import argparse
import importlib
import pkgutil
import re

import pytest

import railvti.cli


def _help(argv, capsys) -> str:
    with pytest.raises(SystemExit) as info:
        railvti.cli.main(argv)
    assert info.value.code == 0
    return capsys.readouterr().out


def _subparsers(parser: argparse.ArgumentParser) -> argparse._SubParsersAction:
    (action,) = (a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
    return action


def test_every_command_module_is_in_commands():
    """A module added to railvti/cli (other than the private _common) is registered."""
    modules = {
        m.name for m in pkgutil.iter_modules(railvti.cli.__path__) if not m.name.startswith("_")
    }
    assert modules == set(railvti.cli.COMMANDS)


def test_parser_has_one_subcommand_per_module_running_its_run():
    sub = _subparsers(railvti.cli.build_parser())
    assert list(sub.choices) == list(railvti.cli.COMMANDS)
    for name, p in sub.choices.items():
        module = importlib.import_module(f"railvti.cli.{name}")
        assert p.get_default("_run") is module.run
        assert p.prog == f"railvti {name}"


def test_top_level_help_lists_all_commands(capsys):
    out = _help(["--help"], capsys)
    assert out.startswith("usage: railvti")
    sub = _subparsers(railvti.cli.build_parser())
    helps = {a.dest: a.help for a in sub._get_subactions()}
    # each command on a line of its own in the commands section, with its help text
    listed = dict(re.findall(r"^    (\w+)\s+(.+)$", out, flags=re.MULTILINE))
    assert list(listed) == list(railvti.cli.COMMANDS)
    for name, text in listed.items():
        assert helps[name].startswith(text.strip())


@pytest.mark.parametrize("name", railvti.cli.COMMANDS)
def test_subcommand_help(name, capsys):
    out = _help([name, "--help"], capsys)
    assert out.startswith(f"usage: railvti {name}")
