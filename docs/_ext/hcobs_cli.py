"""Sphinx extension: the command-line reference, generated from ``hcobs.cli.build_parser()``.

The directive ``hcobs-cli`` (no arguments) walks the argparse parser of the
``hcobs`` command and renders, for every command and sub-command, a section with
its usage line, its description and its options (with ``%(default)s`` and the
like expanded, exactly as ``--help`` shows them). Nothing is copied by hand, so
the reference cannot drift from the parser; no dependency beyond Sphinx.

Use in MyST Markdown::

    ```{hcobs-cli}
    ```
"""

from __future__ import annotations

import argparse

from docutils import nodes
from docutils.parsers.rst import Directive

__all__ = ["command_tree", "setup"]


def command_tree(parser: argparse.ArgumentParser, prefix=("hcobs",)):
    """Yield ``(words, parser)`` for the parser and every sub-command, depth first."""
    yield tuple(prefix), parser
    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction):
            for name, sub in action.choices.items():
                yield from command_tree(sub, (*prefix, name))


def _help_of(parser: argparse.ArgumentParser, action: argparse.Action) -> str:
    if not action.help or action.help == argparse.SUPPRESS:
        return ""
    formatter = parser._get_formatter()
    return formatter._expand_help(action)


def _invocation(parser: argparse.ArgumentParser, action: argparse.Action) -> str:
    formatter = parser._get_formatter()
    return formatter._format_action_invocation(action)


def _usage(parser: argparse.ArgumentParser) -> str:
    formatter = parser._get_formatter()
    formatter._width = 88
    formatter.add_usage(parser.usage, parser._actions, parser._mutually_exclusive_groups)
    return formatter.format_help().strip()


def _subcommands(parser):
    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction):
            helps = {choice.dest: choice.help for choice in action._choices_actions}
            return [(name, helps.get(name) or "") for name in action.choices]
    return []


class HcobsCliDirective(Directive):
    """Render the whole ``hcobs`` command tree as sections."""

    has_content = False
    required_arguments = 0
    optional_arguments = 0

    def run(self):
        from hcobs.cli import build_parser

        document = self.state.document
        sections = []
        for words, parser in command_tree(build_parser()):
            title = " ".join(words)
            section = nodes.section(ids=[nodes.make_id("cli " + title)], names=[title])
            section += nodes.title(text=title)
            section += nodes.literal_block(text=_usage(parser), language="none")
            if parser.description:
                for paragraph in parser.description.split("\n\n"):
                    section += nodes.paragraph(text=" ".join(paragraph.split()))
            subcommands = _subcommands(parser)
            if subcommands:
                items = nodes.definition_list()
                for name, help_text in subcommands:
                    item = nodes.definition_list_item()
                    term = nodes.term()
                    link = nodes.reference(refid=nodes.make_id(f"cli {title} {name}"))
                    link += nodes.literal(text=f"{title} {name}")
                    term += link
                    item += term
                    definition = nodes.definition()
                    definition += nodes.paragraph(text=help_text)
                    item += definition
                    items += item
                section += nodes.rubric(text="Commands")
                section += items
            options = [
                a
                for a in parser._actions
                if not isinstance(a, argparse._SubParsersAction) and a.help != argparse.SUPPRESS
            ]
            if options:
                items = nodes.definition_list()
                for action in options:
                    item = nodes.definition_list_item()
                    term = nodes.term()
                    term += nodes.literal(text=_invocation(parser, action))
                    if action.required:
                        term += nodes.Text(" (required)")
                    item += term
                    definition = nodes.definition()
                    definition += nodes.paragraph(text=_help_of(parser, action))
                    item += definition
                    items += item
                section += nodes.rubric(text="Arguments and options")
                section += items
            document.note_implicit_target(section)
            sections.append(section)
        return sections


def setup(app):
    app.add_directive("hcobs-cli", HcobsCliDirective)
    return {"version": "1", "parallel_read_safe": True, "parallel_write_safe": True}
