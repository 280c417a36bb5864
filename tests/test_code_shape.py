"""The shape of the code: short functions, and a repository that stands on its own.

- No function body in ``hcobs/`` is longer than :data:`MAX_BODY_LINES` lines, counted
  from the first statement after the docstring to the last, nested functions included
  (issue #12). At most two functions may be listed in :data:`ALLOWED_LONG`, each with a
  one-line justification; the list is checked too, so an entry cannot outlive its reason.
- Nothing in the repository refers to documents outside it (the old specification
  and design notes, or the sibling ``shared`` directory): a clone must be enough to
  follow every reference. Methods are cited as ``docs/method.md``.

Reference values: line numbers of source written here by hand (the counter's own test);
the rules themselves for the rest.
"""

from __future__ import annotations

import ast
import re
import textwrap
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PACKAGE = ROOT / "hcobs"

#: Longest function body allowed, in lines.
MAX_BODY_LINES = 80

#: Functions allowed a longer body: ``"hcobs/x/y.py::qualified.name"`` -> one-line reason.
#: At most :data:`MAX_ALLOWED` entries.
ALLOWED_LONG: dict[str, str] = {}

#: How many functions :data:`ALLOWED_LONG` may hold.
MAX_ALLOWED = 2

#: Where the repository's own text lives (relative to the root).
TEXT_ROOTS = ("hcobs", "tests", "analysis", "docs", "README.md", "pyproject.toml")

#: References to documents outside the repository. Built from parts so that this file,
#: which has to name them, does not match its own search.
OUTSIDE_REFERENCES = re.compile(
    "|".join((r"\b" + "SP" + r"EC\b", re.escape("DES" + "IGN.md"), re.escape("../" + "shared")))
)

#: Directories of generated files, never scanned.
_GENERATED = {"__pycache__", "_build", ".ipynb_checkpoints", ".pytest_cache", ".mypy_cache"}


# ------------------------------------------------------------------ function length


def body_lines(node: ast.FunctionDef | ast.AsyncFunctionDef) -> int:
    """Lines from the first statement after the docstring to the end of the last (0 if none)."""
    body = node.body
    first = body[0]
    if (
        isinstance(first, ast.Expr)
        and isinstance(first.value, ast.Constant)
        and isinstance(first.value.value, str)
    ):
        body = body[1:]
    if not body:
        return 0
    end = body[-1].end_lineno
    assert end is not None  # set by ast.parse for every statement
    return end - body[0].lineno + 1


def function_lengths(source: str) -> dict[str, int]:
    """Body length of every function in ``source`` by qualified name (``Class.method``,
    ``outer.<locals>.inner``), as Python's ``__qualname__`` would name it."""
    out: dict[str, int] = {}

    def visit(node: ast.AST, prefix: str) -> None:
        for child in ast.iter_child_nodes(node):
            if isinstance(child, (ast.FunctionDef, ast.AsyncFunctionDef)):
                name = prefix + child.name
                out[name] = body_lines(child)
                visit(child, name + ".<locals>.")
            elif isinstance(child, ast.ClassDef):
                visit(child, prefix + child.name + ".")
            else:
                visit(child, prefix)

    visit(ast.parse(source), "")
    return out


def _package_files() -> list[Path]:
    return sorted(p for p in PACKAGE.rglob("*.py") if not _GENERATED & set(p.parts))


def _key(path: Path, name: str) -> str:
    return f"{path.relative_to(ROOT).as_posix()}::{name}"


def _too_long(path: Path) -> dict[str, int]:
    lengths = function_lengths(path.read_text(encoding="utf-8"))
    return {name: n for name, n in lengths.items() if n > MAX_BODY_LINES}


def test_body_lines_counts_from_after_the_docstring_to_the_last_statement():
    # Hand-counted: f's body after its docstring is lines 5-9 (5 lines, the nested g
    # included); g's body is line 7 alone; h has only a docstring; k has no docstring.
    source = textwrap.dedent(
        '''\
        @decorator
        def f(x):
            """Doc-
            string."""
            y = x
            def g():
                return 1
            return (y +
                    g())
        def h():
            """Only a docstring."""
        class C:
            def k(self):
                pass
        '''
    )
    assert function_lengths(source) == {"f": 5, "f.<locals>.g": 1, "h": 0, "C.k": 1}


@pytest.mark.parametrize("path", _package_files(), ids=lambda p: p.relative_to(ROOT).as_posix())
def test_no_function_body_is_longer_than_the_limit(path):
    long = {name: n for name, n in _too_long(path).items() if _key(path, name) not in ALLOWED_LONG}
    assert not long, (
        f"function bodies over {MAX_BODY_LINES} lines in {path.relative_to(ROOT)}: "
        + ", ".join(f"{name} ({n})" for name, n in sorted(long.items()))
        + " - split them into short, well-named functions"
    )


def test_the_allow_list_is_short_justified_and_still_needed():
    assert len(ALLOWED_LONG) <= MAX_ALLOWED, f"at most {MAX_ALLOWED} long functions may be allowed"
    for key, reason in ALLOWED_LONG.items():
        assert reason.strip() and "\n" not in reason, f"{key}: give a one-line justification"
        file, _, name = key.partition("::")
        path = ROOT / file
        assert path.is_file(), f"{key}: {file} does not exist any more"
        lengths = function_lengths(path.read_text(encoding="utf-8"))
        assert name in lengths, f"{key}: no function {name} in {file} any more"
        assert lengths[name] > MAX_BODY_LINES, (
            f"{key} is {lengths[name]} lines now, within the limit: remove it from ALLOWED_LONG"
        )


# ------------------------------------------------------------------ self-contained


def _text_files() -> list[Path]:
    files = []
    for entry in TEXT_ROOTS:
        path = ROOT / entry
        candidates = [path] if path.is_file() else sorted(path.rglob("*"))
        files += [
            p for p in candidates if p.is_file() and not _GENERATED & set(p.relative_to(ROOT).parts)
        ]
    return [p for p in files if p != Path(__file__).resolve()]


def test_nothing_refers_to_documents_outside_the_repository():
    found = []
    for path in _text_files():
        try:
            text = path.read_text(encoding="utf-8")
        except UnicodeDecodeError:
            continue  # a binary file (image, archive): no references to read
        for number, line in enumerate(text.splitlines(), start=1):
            match = OUTSIDE_REFERENCES.search(line)
            if match:
                found.append(f"{path.relative_to(ROOT)}:{number}: {match.group(0)}")
    assert not found, (
        "references to documents outside the repository (cite docs/method.md instead):\n"
        + "\n".join(found)
    )
