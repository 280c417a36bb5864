"""Running the command line in-process for the tests."""

from __future__ import annotations

from hcobs.cli import main


def run(capsys, *argv):
    """(exit status, stdout, stderr) of ``hcobs ARGV``; argparse usage errors give their code."""
    try:
        status = main([str(a) for a in argv])
    except SystemExit as exc:  # argparse usage errors
        status = exc.code
    out, err = capsys.readouterr()
    return status, out, err
