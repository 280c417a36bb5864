"""Sphinx extension: one API page per package, generated from the package itself.

The directive ``hcobs-package`` renders a package of hcobs as it is at build time:

1. the package docstring;
2. a table of its public names with their one-line summaries;
3. one section per public submodule (in alphabetical order): the submodule's
   docstring (the method notes live there), then every name of the submodule's
   ``__all__``, documented with autodoc.

A name the package re-exports (it is in the package's ``__all__``) is documented
under the package, ``hcobs.roads.Profile``: the path users import from, and one
that does not change when a submodule is split in two. Other names are documented
under their submodule. Submodules without ``__all__`` (the command modules of
``hcobs.cli``) and private ones (``_name``) are left out. Module-level constants
are rendered with their ``#:`` comment, read from the module that defines them.

So a page never lists modules or names by hand, and survives the splitting,
merging or renaming of submodules without an edit. Use it in MyST Markdown::

    ```{eval-rst}
    .. hcobs-package:: hcobs.roads
    ```
"""

from __future__ import annotations

import importlib
import inspect
import pkgutil
import re
from dataclasses import dataclass

__all__ = ["ModuleSection", "escape_bars", "package_contents", "setup"]

_VALUE_WIDTH = 70  # longer constant values (dicts of presets, ...) are not printed
_LITERAL = re.compile(r"(``.+?``|`[^`]+`)")
_BARS = re.compile(r"(?<![\\|\w])\|([^|`\s][^|`]*?)\|(?![\w|])")


def escape_bars(line: str) -> str:
    """``peak |acc|`` in prose is an absolute value, not a reST substitution: escape it."""
    parts = _LITERAL.split(line)
    for i in range(0, len(parts), 2):  # even parts lie outside backtick literals
        parts[i] = _BARS.sub(r"\\|\1\\|", parts[i])
    return "".join(parts)


@dataclass(frozen=True)
class ModuleSection:
    """A submodule of a package page: its name and the names it documents, by source order."""

    module: str
    names: tuple[str, ...]


def _source_order(module_name: str, names) -> list[str]:
    try:
        from sphinx.pycode import ModuleAnalyzer

        analyzer = ModuleAnalyzer.for_module(module_name)
        analyzer.analyze()
        order = analyzer.tagorder
    except Exception:  # no Sphinx, or a module without Python source: keep the __all__ order
        order = {}
    return sorted(names, key=lambda name: order.get(name, len(order)))


def package_contents(package_name: str) -> list[ModuleSection]:
    """The public submodules of a package and the names each one documents.

    A submodule is public when its name has no leading underscore, it is not itself
    a package (subpackages have their own page) and it defines ``__all__``.
    """
    package = importlib.import_module(package_name)
    sections = []
    for info in sorted(pkgutil.iter_modules(package.__path__), key=lambda i: i.name):
        if info.name.startswith("_") or info.ispkg:
            continue
        module_name = f"{package_name}.{info.name}"
        module = importlib.import_module(module_name)
        names = getattr(module, "__all__", None)
        if names is None:
            continue
        sections.append(ModuleSection(module_name, tuple(_source_order(module_name, names))))
    return sections


def _kind(obj) -> str:
    if inspect.isclass(obj):
        return "exception" if issubclass(obj, BaseException) else "class"
    if callable(obj):
        return "function"
    return "data"


def _attribute_doc(module_names, name: str) -> list[str]:
    """The ``#:`` comment (or docstring after the assignment) of a module-level name."""
    from sphinx.pycode import ModuleAnalyzer

    for module_name in module_names:
        try:
            analyzer = ModuleAnalyzer.for_module(module_name)
            docs = analyzer.find_attr_docs()
        except Exception:
            continue
        if ("", name) in docs:
            return list(docs[("", name)])
    return []


def _data_directive(full_name: str, obj, doc: list[str]) -> list[str]:
    module, _, name = full_name.rpartition(".")
    lines = [f".. py:currentmodule:: {module}", "", f".. py:data:: {name}"]
    value = repr(obj)
    if len(value) <= _VALUE_WIDTH and "\n" not in value:
        lines.append(f"   :value: {value}")
    lines.append("")
    lines += [f"   {escape_bars(line)}" if line else "" for line in doc]
    return [*lines, ""]


def _summary(obj, kind: str, doc: list[str]) -> str:
    if kind == "data":
        text = doc[0] if doc else ""
    else:
        text = (inspect.getdoc(obj) or "").strip().split("\n\n")[0].replace("\n", " ")
    return escape_bars(text)


class _Page:
    """Builds the reST of one package page."""

    def __init__(self, package_name: str):
        self.package_name = package_name
        self.package = importlib.import_module(package_name)
        self.exported = set(getattr(self.package, "__all__", ()))
        self.sections = package_contents(package_name)
        self.entries: list[tuple[str, str, str]] = []  # (full name, kind, summary)
        self.body: list[str] = []
        self.done: set[str] = set()

    def _document(self, owner: str, name: str, defining_modules) -> None:
        home = self.package_name if name in self.exported else owner
        full_name = f"{home}.{name}"
        if full_name in self.done:  # a name two submodules both export
            return
        self.done.add(full_name)
        obj = getattr(importlib.import_module(owner), name)
        kind = _kind(obj)
        doc = _attribute_doc(defining_modules, name) if kind == "data" else []
        self.entries.append((full_name, kind, _summary(obj, kind, doc)))
        if kind == "data":
            self.body += _data_directive(full_name, obj, doc)
        else:
            self.body += [f".. auto{kind}:: {full_name}", ""]

    def _section(self, section: ModuleSection) -> None:
        title = f"``{section.module}``"
        self.body += [title, "-" * len(title), ""]
        self.body += [f".. automodule:: {section.module}", "   :no-members:"]
        if section.module.rpartition(".")[2] in self.exported:
            # hcobs.lti.observability is both a module and the function the package
            # exports: the function keeps the name, the module text is not indexed.
            self.body.append("   :no-index:")
        self.body.append("")
        # Constants re-exported from elsewhere keep the comment of their defining module.
        defining = (section.module, "hcobs.constants")
        for name in section.names:
            self._document(section.module, name, defining)

    def _package_names(self) -> None:
        """Names the package exports that no public submodule lists (e.g. ``hcobs.InputError``)."""
        listed = {name for section in self.sections for name in section.names}
        own = [name for name in sorted(self.exported) if name not in listed]
        for name in own:
            self._document(self.package_name, name, (self.package_name,))

    def _table(self) -> list[str]:
        if not self.entries:
            return []
        lines = [".. list-table::", "   :widths: 35 65", "   :class: hcobs-api-summary", ""]
        for full_name, kind, summary in self.entries:
            role = {"class": "class", "exception": "exc", "function": "func"}.get(kind, "data")
            lines += [f"   * - :py:{role}:`~{full_name}`", f"     - {summary or ' '}"]
        return [*lines, ""]

    def rest(self) -> list[str]:
        self._package_names()
        own_body, self.body = self.body, []
        for section in self.sections:
            self._section(section)
        head = [f".. automodule:: {self.package_name}", "   :no-members:", ""]
        return head + self._table() + own_body + self.body


def setup(app):
    # Sphinx and docutils are imported here, so that package_contents (used by
    # tests/test_docs.py) needs nothing but hcobs.
    from docutils import nodes
    from docutils.parsers.rst import Directive
    from docutils.statemachine import StringList
    from sphinx.util.nodes import nested_parse_with_titles

    class PackageDirective(Directive):
        """``.. hcobs-package:: hcobs.roads``: the whole API page of a package."""

        required_arguments = 1
        has_content = False

        def run(self):
            page = _Page(self.arguments[0])
            source = f"<hcobs-package {self.arguments[0]}>"
            content = StringList(page.rest(), source=source)
            node = nodes.section()
            node.document = self.state.document
            nested_parse_with_titles(self.state, content, node)
            return node.children

    app.add_directive("hcobs-package", PackageDirective)
    return {"parallel_read_safe": True, "parallel_write_safe": True}
