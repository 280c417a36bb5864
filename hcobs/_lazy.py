"""Lazy package namespaces (PEP 562), one home for the packages that load on first use.

``hcobs.pipeline``, ``hcobs.phone`` and ``hcobs.estimation`` list their public names and
the submodule defining each; a name (or a submodule) is imported on first use, so that
importing one submodule does not import the whole package (the command line's start-up,
``docs/architecture.md``). Their ``__init__`` files are generated from each submodule's
``__all__``.
"""

from __future__ import annotations

import importlib
from collections.abc import Callable, Mapping
from typing import Any

__all__ = ["lazy_namespace"]


def lazy_namespace(
    package: str, namespace: dict[str, Any], home: Mapping[str, str], submodules: frozenset[str]
) -> tuple[Callable[[str], Any], Callable[[], list[str]]]:
    """The ``(__getattr__, __dir__)`` of ``package``, whose globals are ``namespace``.

    ``home`` maps each public name to the submodule that defines it; ``submodules`` are
    the package's public submodules. A value, once imported, is stored in ``namespace``
    so that the next access is a plain attribute lookup.
    """

    def __getattr__(name: str) -> Any:
        if name in home:
            value = getattr(importlib.import_module(f"{package}.{home[name]}"), name)
        elif name in submodules:
            value = importlib.import_module(f"{package}.{name}")
        else:
            raise AttributeError(f"module {package!r} has no attribute {name!r}")
        namespace[name] = value
        return value

    def __dir__() -> list[str]:
        return sorted(set(namespace) | set(home) | set(submodules))

    return __getattr__, __dir__
