"""The ``hcobs`` command line: a thin argparse layer over the library.

The commands come from the modules named in :data:`COMMAND_MODULES`, in that
order (the order of ``hcobs --help``). Each defines ``register(subparsers)``,
which adds its sub-parsers and sets ``func`` (a callable taking the parsed
arguments and returning an exit status). Modules import the heavy parts of the
library inside ``func``, so ``hcobs --help`` stays fast.

A command line that starts with a command's name builds the parser of that command
alone (:data:`COMMANDS` names the modules that add to it): its options, help and
errors are the same as in the whole parser, and the start-up of every command no
longer pays for the argparse set-up (and the imports) of all the others (about 240
options). Anything else (``hcobs``, ``hcobs --help``, a mistyped command) builds the
whole parser.

The program's own run keeps freed memory for reuse (:mod:`hcobs._allocator`).

Exit status: 0 success, 2 bad input (one line on stderr, no traceback), 1 an
internal error.
"""

from __future__ import annotations

import argparse
import importlib
import sys

from hcobs._validation import InputError

__all__ = ["COMMANDS", "COMMAND_MODULES", "build_parser", "main"]

#: The modules of this package that contribute commands, in ``--help`` order.
#: ``report_sensitivity`` adds to the ``report`` group that ``design`` defines.
COMMAND_MODULES = (
    "design",
    "report_sensitivity",
    "road",
    "iri",
    "simulate",
    "import_export",
    "estimate",
    "tune_noise",
    "calibrate",
    "fleet",
)

#: Each command (the first word after ``hcobs``) and the modules of :data:`COMMAND_MODULES`
#: that add to its parser (tests/test_cli_startup.py checks it against ``register``).
COMMANDS: dict[str, tuple[str, ...]] = {
    "design": ("design",),
    "report": ("design", "report_sensitivity"),
    "road": ("road",),
    "iri": ("iri",),
    "simulate": ("simulate",),
    "simulate-hump": ("simulate",),
    "import": ("import_export",),
    "estimate": ("estimate",),
    "tune-noise": ("tune_noise",),
    "calibrate": ("calibrate",),
    "fleet": ("fleet",),
}


class _Parser(argparse.ArgumentParser):
    """ArgumentParser whose usage errors are one line and exit 2."""

    def error(self, message):  # pragma: no cover - exercised through main()
        self.exit(2, f"{self.prog}: error: {message}\n")


def build_parser(command: str | None = None) -> argparse.ArgumentParser:
    """The ``hcobs`` parser: of every command, or of ``command`` alone (a key of :data:`COMMANDS`).

    A name that is not a command builds the whole parser (whose error then names the
    commands there are).
    """
    from hcobs import __version__

    parser = _Parser(
        prog="hcobs",
        description="Road profile and IRI estimation from a smartphone in an ordinary car.",
    )
    parser.add_argument("--version", action="version", version=f"hcobs {__version__}")
    subparsers = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=_Parser)
    subparsers.required = True
    for name in COMMANDS.get(command or "", COMMAND_MODULES):
        importlib.import_module(f"{__name__}.{name}").register(subparsers)
    return parser


def main(argv=None) -> int:
    """Run the command line; return the exit status.

    ``argv=None`` is the program's own run (``sys.argv``): its process then keeps freed
    memory for reuse (:func:`hcobs._allocator.keep_freed_memory`); a call with a list
    (tests, notebooks) leaves the caller's process as it is.
    """
    if argv is None:
        from hcobs._allocator import keep_freed_memory

        keep_freed_memory()
    argv = sys.argv[1:] if argv is None else list(argv)
    parser = build_parser(argv[0] if argv else None)
    args = parser.parse_args(argv)
    try:
        status = args.func(args)
    except InputError as exc:
        print(f"hcobs {args.command}: error: {exc}", file=sys.stderr)
        return 2
    except (FileNotFoundError, IsADirectoryError, PermissionError) as exc:
        name = exc.filename if exc.filename is not None else ""
        print(f"hcobs {args.command}: error: {exc.strerror}: {name}", file=sys.stderr)
        return 2
    except BrokenPipeError:  # pragma: no cover - e.g. `hcobs ... | head`
        return 0
    return 0 if status is None else int(status)


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
