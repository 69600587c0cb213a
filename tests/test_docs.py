"""The README and the user guide against the code: every command line they show uses
options the command has, and the API page lists every name ``railvti`` exports."""

from __future__ import annotations

import argparse
import re
from pathlib import Path

import pytest

import railvti
from railvti.cli import build_parser

ROOT = Path(__file__).resolve().parents[1]
PAGES = [ROOT / "README.md", *sorted((ROOT / "docs").glob("**/*.md"))]
PAGES = [p for p in PAGES if "_build" not in p.parts]

#: a shell block of a Markdown page
_BLOCK = re.compile(r"```(?:sh|console)\n(.*?)```", re.S)
#: a railvti command at the start of a line (after an optional prompt or .venv/bin/)
_COMMAND = re.compile(r"^(?:\$ )?(?:\.venv/bin/)?railvti (?:--debug )?([a-z]+)(.*)$")


def _command_lines(page: Path) -> list[tuple[str, str]]:
    """``(subcommand, rest of the line)`` of every railvti command in the page's shell
    blocks, continuation lines joined, comments and later commands (``&&``) cut."""
    found = []
    for block in _BLOCK.findall(page.read_text(encoding="utf-8")):
        for line in block.replace("\\\n", " ").splitlines():
            for part in line.split("&&"):
                m = _COMMAND.match(part.split(" #")[0].strip())
                if m:
                    found.append(m.groups())
    return found


def _options(sub: str) -> set[str]:
    parser = build_parser()
    action = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
    return {o for a in action.choices[sub]._actions for o in a.option_strings}


CASES = [(p, sub, rest) for p in PAGES for sub, rest in _command_lines(p)]


def test_the_pages_show_commands():
    # guards the extraction: a changed fence or prompt would leave nothing to check
    assert {p.name for p, _, _ in CASES} >= {"README.md", "run.md", "sweep.md"}
    assert {sub for _, sub, _ in CASES} >= {"run", "paper", "envelope", "compare", "receptance"}


@pytest.mark.parametrize(
    "page, sub, rest", CASES, ids=[f"{p.name}:{s}{r[:30]}" for p, s, r in CASES]
)
def test_every_option_shown_exists(page, sub, rest):
    options = _options(sub)
    shown = set(re.findall(r"(?<![\w-])--[a-z][a-z0-9-]*", rest))
    assert shown <= options, f"{page.name}: railvti {sub}: no option {sorted(shown - options)}"


def _api_page_names() -> dict[str, set[str]]:
    """module -> the names the API page lists under its ``currentmodule``."""
    listed: dict[str, set[str]] = {}
    module = None
    for line in (ROOT / "docs" / "api.rst").read_text(encoding="utf-8").splitlines():
        if line.startswith(".. currentmodule:: "):
            module = line.split()[-1]
        elif re.fullmatch(r"   ~?[\w.]+", line) and module:
            listed.setdefault(module, set()).add(line.strip())
    return listed


def test_the_api_page_lists_every_export():
    missing = set(railvti.__all__) - _api_page_names().get("railvti", set())
    assert not missing, f"docs/api.rst does not list railvti.{sorted(missing)}"
