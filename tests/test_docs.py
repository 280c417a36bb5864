"""The documentation: every tutorial executes, and the site covers the whole package.

The tutorials (``docs/tutorials/*.md``) are MyST Markdown notebooks. Each is read with
jupytext and executed in a fresh kernel with nbclient, as the docs build does with
myst-nb; a failing cell fails the test with the cell's traceback, and so does a cell
that writes to stderr (a warning: the ``-W`` docs build would fail on it too). These
tests need the ``docs`` extra (jupytext, nbclient, ipykernel) and are skipped with a
reason without it. The structural checks at the end need nothing but hcobs.
"""

from __future__ import annotations

import argparse
import importlib
import importlib.util
import os
import pkgutil
import re
import subprocess
import sys
from pathlib import Path

import pytest

import hcobs

DOCS = Path(__file__).resolve().parent.parent / "docs"
TUTORIALS = sorted((DOCS / "tutorials").glob("[0-9][0-9]_*.md"))
TIMEOUT_S = 300


def _docs_extra():
    missing = [
        name
        for name in ("jupytext", "nbclient", "ipykernel")
        if importlib.util.find_spec(name) is None
    ]
    if missing:
        pytest.skip(
            f"the docs extra is not installed (missing {', '.join(missing)}): "
            "pip install '.[docs]' to execute the tutorials"
        )
    import jupytext
    import nbclient

    return jupytext, nbclient


@pytest.mark.slow
@pytest.mark.parametrize("path", TUTORIALS, ids=[p.stem for p in TUTORIALS])
def test_tutorial_executes(path, tmp_path, monkeypatch):
    jupytext, nbclient = _docs_extra()
    monkeypatch.setenv("JUPYTER_PLATFORM_DIRS", "1")
    monkeypatch.setenv("MPLBACKEND", "module://matplotlib_inline.backend_inline")
    notebook = jupytext.read(path)
    client = nbclient.NotebookClient(
        notebook,
        timeout=TIMEOUT_S,
        kernel_name="python3",
        resources={"metadata": {"path": str(tmp_path)}},
    )
    try:
        client.execute()
    except nbclient.exceptions.CellExecutionError as exc:
        pytest.fail(f"{path.name}: a cell failed:\n{exc}", pytrace=False)
    code_cells = [cell for cell in notebook.cells if cell.cell_type == "code"]
    stderr = [
        (k, "".join(output.get("text", "")))
        for k, cell in enumerate(code_cells)
        for output in cell.outputs
        if output.get("output_type") == "stream" and output.get("name") == "stderr"
    ]
    assert not stderr, f"{path.name}: code cell(s) wrote to stderr (warnings?): {stderr}"
    images = sum(
        "image/png" in output.get("data", {}) for cell in code_cells for output in cell.outputs
    )
    assert images >= 1, f"{path.name}: no figure was produced"


@pytest.mark.slow
def test_site_builds_without_warnings(tmp_path):
    """The Sphinx build with warnings as errors, tutorials not executed (they are above).

    Catches what the docstrings, the API pages, the CLI reference or json.md break
    (an undefined reST substitution, a duplicate label, a missing page) in ~20 s.
    """
    missing = [
        name for name in ("sphinx", "myst_nb", "numpydoc") if importlib.util.find_spec(name) is None
    ]
    if missing:
        pytest.skip(f"the docs extra is not installed (missing {', '.join(missing)})")
    env = {**os.environ, "HCOBS_DOCS_EXECUTE": "off"}
    build = subprocess.run(
        [
            sys.executable,
            "-m",
            "sphinx",
            "-W",
            "--keep-going",
            "-q",
            "-b",
            "html",
            str(DOCS),
            str(tmp_path / "html"),
        ],
        capture_output=True,
        text=True,
        env=env,
        timeout=600,
        check=False,
    )
    assert build.returncode == 0, f"sphinx-build failed:\n{build.stderr[-4000:]}"
    assert (tmp_path / "html" / "cli.html").exists()


# -- structure of the site (no docs extra needed) ----------------------------------------------


def test_the_tutorials_are_numbered_in_order_each_ending_in_exercises():
    numbers = [int(p.stem[:2]) for p in TUTORIALS]
    assert numbers == list(range(1, len(numbers) + 1)) and len(numbers) >= 9
    for path in TUTORIALS:
        text = path.read_text(encoding="utf-8")
        assert text.startswith("---\njupytext:"), f"{path.name}: not a MyST notebook"
        headings = re.findall(r"^## (.+)$", text, flags=re.MULTILINE)
        assert headings and headings[-1] == "Exercises", f"{path.name}: must end in exercises"
        assert re.search(r"^1\. ", text.split("## Exercises")[-1], flags=re.MULTILINE)
        assert "```{code-cell} ipython3" in text


def test_every_tutorial_and_reference_page_is_in_the_site():
    index = (DOCS / "index.md").read_text(encoding="utf-8")
    for page in ("method", "architecture", "tutorials/index", "api/index", "cli", "json"):
        assert f"\n{page}\n" in index, f"{page} missing from the site's toctree"
    tutorials = (DOCS / "tutorials" / "index.md").read_text(encoding="utf-8")
    for path in TUTORIALS:
        assert f"\n{path.stem}\n" in tutorials, f"{path.stem} missing from the tutorials toctree"


def _public_modules():
    names = ["hcobs"]
    for info in pkgutil.walk_packages(hcobs.__path__, "hcobs."):
        parts = info.name.split(".")
        if any(part.startswith("_") for part in parts):
            continue
        if parts[:2] == ["hcobs", "cli"] and len(parts) > 2:
            continue  # the command modules: documented by the CLI reference
        names.append(info.name)
    return names


def _api_extension():
    spec = importlib.util.spec_from_file_location("hcobs_api_ext", DOCS / "_ext" / "hcobs_api.py")
    module = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = module  # its dataclass looks itself up there
    spec.loader.exec_module(module)
    return module


def test_every_public_module_has_an_api_page():
    """One page per package; it documents every public submodule and its whole ``__all__``."""
    api = DOCS / "api"
    index = (api / "index.md").read_text(encoding="utf-8")
    extension = _api_extension()
    modules = _public_modules()
    packages = [name for name in modules if hasattr(importlib.import_module(name), "__path__")]
    for name in packages:
        page = api / f"{name}.md"
        assert page.exists(), f"no API page for package {name}: add docs/api/{name}.md"
        assert f".. hcobs-package:: {name}\n" in page.read_text(encoding="utf-8")
        assert f"\n{name}\n" in index, f"{name} missing from the API toctree"
    documented = {
        section.module: set(section.names)
        for package in packages
        for section in extension.package_contents(package)
    }
    for name in set(modules) - set(packages):
        assert name in documented, f"{name} is on no API page (does it define __all__?)"
        assert documented[name] == set(importlib.import_module(name).__all__)


def test_cli_reference_walks_every_command():
    pytest.importorskip("docutils", reason="the docs extra is not installed (docutils)")
    spec = importlib.util.spec_from_file_location("hcobs_cli_ext", DOCS / "_ext" / "hcobs_cli.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    from hcobs.cli import build_parser

    parser = build_parser()
    walked = {" ".join(words) for words, _ in module.command_tree(parser)}
    expected = {"hcobs"}
    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction):
            expected |= {f"hcobs {name}" for name in action.choices}
    assert expected <= walked
    assert "hcobs road generate" in walked and "hcobs report observability" in walked
