"""The command line's start-up: building the parser imports none of the heavy libraries.

``hcobs --help`` and argument errors must stay fast, and every command's own run imports
what it needs inside its function (docs/architecture.md). A fresh interpreter shows which
modules the parser pulled in; no timing is asserted (machines here are noisy).
"""

from __future__ import annotations

import json
import subprocess
import sys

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
