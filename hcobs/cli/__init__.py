"""The ``hcobs`` command line: a thin argparse layer over the library.

The commands come from the modules named in :data:`COMMAND_MODULES`, in that
order (the order of ``hcobs --help``). Each defines ``register(subparsers)``,
which adds its sub-parsers and sets ``func`` (a callable taking the parsed
arguments and returning an exit status). Modules import the heavy parts of the
library inside ``func``, so ``hcobs --help`` stays fast.

Exit status: 0 success, 2 bad input (one line on stderr, no traceback), 1 an
internal error."""

from __future__ import annotations

__all__ = []
