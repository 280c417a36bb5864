"""The command line's start-up: building the parser imports none of the heavy libraries.

``hcobs --help`` and argument errors must stay fast, and every command's own run imports
what it needs inside its function (docs/architecture.md). A fresh interpreter shows which
modules the parser pulled in; no timing is asserted (machines here are noisy). A command
line builds its own command's parser only: the whole parser is the oracle of its part.
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys

from hcobs.cli import COMMAND_MODULES, COMMANDS, build_parser

HEAVY = (
    "control",
    "scipy.signal",
    "scipy.linalg",
    "matplotlib",
    "cvxpy",
    "dask",
    "distributed",
    "hcobs.estimation",
    "hcobs.fleet",
)


def test_building_the_parser_imports_no_heavy_module():
    code = (
        "import json, sys\n"
        "from hcobs.cli import build_parser\n"
        "build_parser()\n"
        f"print(json.dumps([m for m in {HEAVY!r} if m in sys.modules]))\n"
    )
    result = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert result.returncode == 0, result.stderr
    assert json.loads(result.stdout) == []


def _subparsers(parser):
    """The sub-parsers of ``parser`` by name (none if it has no sub-commands)."""
    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction):
            return dict(action.choices)
    return {}


def _helps(parser, prefix=()) -> dict:
    """Every (nested) sub-command's help text, by its words."""
    helps = {}
    for name, sub in _subparsers(parser).items():
        helps[(*prefix, name)] = sub.format_help()
        helps |= _helps(sub, (*prefix, name))
    return helps


def test_each_commands_own_parser_is_the_whole_parsers_part():
    """The oracle is the parser of every command: ``build_parser(command)`` (what ``main``
    builds for ``hcobs COMMAND ...``) must hold that command, with its nested reports,
    with the same options and help, and every command must be in ``COMMANDS``."""
    whole = build_parser()
    assert set(_subparsers(whole)) == set(COMMANDS)
    assert {m for modules in COMMANDS.values() for m in modules} == set(COMMAND_MODULES)
    every_help = _helps(whole)
    for command in COMMANDS:
        own = build_parser(command)
        assert command in _subparsers(own)
        own_helps = {words: text for words, text in _helps(own).items() if words[0] == command}
        assert own_helps == {w: t for w, t in every_help.items() if w[0] == command}, command


def test_a_word_that_is_no_command_gets_the_whole_parser():
    parser = build_parser("nope")
    assert set(_subparsers(parser)) == set(COMMANDS)


def test_the_design_command_imports_nothing_that_import_control_does_not_besides_hcobs():
    """``hcobs design`` is the start-up of the issue's ratio, measured against ``import
    control``: past that, it may only import hcobs's own modules (none of the other
    commands' modules either)."""
    code = (
        "import json, sys, io, contextlib\n"
        "import control\n"
        "before = set(sys.modules)\n"
        "from hcobs.cli import main\n"
        "with contextlib.redirect_stdout(io.StringIO()):\n"
        "    status = main(['design', '--sensors', 'acc,gyro'])\n"
        "print(json.dumps([status, sorted(set(sys.modules) - before)]))\n"
    )
    result = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert result.returncode == 0, result.stderr
    status, added = json.loads(result.stdout)
    assert status == 0
    assert [name for name in added if not name.startswith("hcobs.") and name != "hcobs"] == []
    commands = [name for name in added if name.startswith("hcobs.cli.")]
    assert commands == ["hcobs.cli._common", "hcobs.cli.design"]
