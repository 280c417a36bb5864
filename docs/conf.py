"""Sphinx configuration of the hcobs documentation.

Build (from the repository root, with the ``docs`` extra installed)::

    sphinx-build -W --keep-going -b html docs docs/_build/html

The tutorials in ``docs/tutorials/`` are MyST Markdown notebooks (jupytext
format): myst-nb executes every one of them at build time, and a failing cell,
a warning printed by a cell or an unresolved reference fails a ``-W`` build.
``HCOBS_DOCS_EXECUTE=off`` skips execution (a quick look at the prose only).
"""

from __future__ import annotations

import os
import re
import sys
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE / "_ext"))
# A source checkout builds the documentation of that checkout, installed or not.
sys.path.insert(0, str(HERE.parent))

from hcobs_api import escape_bars  # noqa: E402

import hcobs  # noqa: E402

project = "hcobs"
author = "hcobs developers"
copyright = "hcobs developers, MIT licence"
release = hcobs.__version__
version = release

extensions = [
    "myst_nb",
    "sphinx.ext.autodoc",
    "sphinx.ext.mathjax",
    "sphinx.ext.viewcode",
    "numpydoc",
    "hcobs_cli",
    "hcobs_api",
]

exclude_patterns = [
    "_build",
    "README.md",
    "jupyter_execute",
    ".jupyter_cache",
    "**.ipynb_checkpoints",
]
source_suffix = {".rst": "restructuredtext", ".md": "myst-nb"}
root_doc = "index"

# -- MyST and myst-nb ------------------------------------------------------------------------
myst_enable_extensions = ["dollarmath", "amsmath", "colon_fence", "deflist"]
myst_heading_anchors = 3
nb_execution_mode = os.environ.get("HCOBS_DOCS_EXECUTE", "force")
nb_execution_timeout = 300  # per cell, s; each tutorial runs in well under a minute
nb_execution_raise_on_error = True  # a failing cell fails the build
nb_execution_show_tb = True
nb_output_stderr = "warn"  # a cell writing to stderr (a warning) is a build warning
nb_merge_streams = True
nb_execution_excludepatterns = []
nb_execution_in_temp = True  # tutorials run in a temporary folder: they cannot litter docs/

# -- autodoc and numpydoc --------------------------------------------------------------------
autodoc_default_options = {"members": True, "member-order": "bysource"}
autodoc_typehints = "none"  # the numpydoc Parameters sections carry the types
autodoc_preserve_defaults = True
numpydoc_show_class_members = False
numpydoc_class_members_toctree = False
numpydoc_attributes_as_param_list = True
numpydoc_xref_param_type = False

# -- HTML ------------------------------------------------------------------------------------
# pydata-sphinx-theme, as numpy and scipy: the top-level pages (Method, Tutorials, Layout,
# API, command line, JSON) in the navbar, and the whole site tree in the left sidebar on
# every page (the theme's own sidebar shows only the current section's children, which
# leaves pages without children, such as Method, with no navigation at all).
html_theme = "pydata_sphinx_theme"
html_title = f"hcobs {release}"
html_theme_options = {
    "header_links_before_dropdown": 6,
    "navbar_align": "left",
    "navbar_persistent": ["search-button"],
    "navbar_end": ["theme-switcher"],
    "show_nav_level": 1,
    "navigation_depth": 3,
    "show_toc_level": 2,
    "secondary_sidebar_items": ["page-toc"],
    "footer_start": ["copyright"],
    "footer_end": ["sphinx-version"],
}
html_sidebars = {"**": ["site-nav"]}
templates_path = ["_templates"]
html_static_path = ["_static"]
html_css_files = ["hcobs.css"]
highlight_language = "none"  # docstring literal blocks are formulas and formats, not code


# -- docstring adjustments -------------------------------------------------------------------
_UNDERLINE = re.compile(r"^\s*([-=~^])\1{2,}\s*$")


def _module_sections_to_rubrics(lines: list[str]) -> list[str]:
    """Module docstrings use numpydoc-style underlined headings; render them as rubrics.

    As reST section titles they would become document sections whose implicit labels
    (``references``, ...) clash between the API pages.
    """
    out: list[str] = []
    i = 0
    while i < len(lines):
        line = lines[i]
        nxt = lines[i + 1] if i + 1 < len(lines) else ""
        if (
            line.strip()
            and not _UNDERLINE.match(line)
            and _UNDERLINE.match(nxt)
            and len(nxt.strip()) >= len(line.strip()) - 1
            and not line.startswith(" ")
        ):
            out += [f".. rubric:: {line.strip()}", ""]
            i += 2
            continue
        out.append(line)
        i += 1
    return out


def _process_docstring(app, what, name, obj, options, lines):
    if what == "module":
        lines[:] = _module_sections_to_rubrics(lines)
    lines[:] = [escape_bars(line) for line in lines]


def setup(app):
    # Run before numpydoc (priority 500) so it sees the adjusted text.
    app.connect("autodoc-process-docstring", _process_docstring, priority=400)
