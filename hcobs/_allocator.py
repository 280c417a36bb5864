"""Keep freed memory in the process for a command's run (glibc's ``malloc`` settings).

A command such as ``hcobs estimate`` allocates and frees arrays of a drive's length
(1–30 MB each) many times over. With its defaults glibc hands such a block back to the
kernel when it is freed (it is ``mmap``-ed, or it trims the top of the heap), so the
next array of that size page-faults every page in again. On this project's 2-core test
machine (a virtual machine, where a fault costs ~3 µs) the 13 km estimate of
``python -m analysis.bench_cli`` took 63 000 page faults (``hcobs design`` 27 000); with
the settings 49 500, and 0.165 s less (median of 16 interleaved pairs, wall and CPU
alike). Three ``mallopt`` settings keep the blocks for reuse:

- ``M_MMAP_THRESHOLD`` 32 MiB (glibc's largest on 64-bit): smaller blocks come from
  the heap, so they can be reused;
- ``M_TRIM_THRESHOLD`` 512 MiB: the heap's free top is returned only past that;
- ``M_TOP_PAD`` 64 MiB: the heap grows in steps of that, not a page at a time.

The peak memory grows little (the 1-hour 200 Hz estimate: 438 → 467 MB), and all of it
is returned at exit. Only the command line applies this, for its own process
(:func:`hcobs.cli.main` run as the program); a library user's process is left as it is.
Where the C library has no ``mallopt`` (macOS, Windows) or the user chose the settings
(``MALLOC_*_`` or ``GLIBC_TUNABLES`` in the environment) nothing is changed.
"""

from __future__ import annotations

import os
import sys

__all__ = ["ALLOCATOR_SETTINGS", "keep_freed_memory"]

#: ``(mallopt parameter, value in bytes)``: the parameter numbers of glibc's ``malloc.h``.
ALLOCATOR_SETTINGS = (
    (-3, 32 << 20),  # M_MMAP_THRESHOLD
    (-1, 512 << 20),  # M_TRIM_THRESHOLD
    (-2, 64 << 20),  # M_TOP_PAD
)

#: Environment variables through which a user sets glibc's malloc: then theirs stand.
_USER_SETTINGS = (
    "GLIBC_TUNABLES",
    "MALLOC_MMAP_THRESHOLD_",
    "MALLOC_TRIM_THRESHOLD_",
    "MALLOC_TOP_PAD_",
    "MALLOC_ARENA_MAX",
)


def keep_freed_memory() -> bool:
    """Apply :data:`ALLOCATOR_SETTINGS` to this process; True if glibc took all of them.

    False (nothing changed) off Linux, without glibc's ``mallopt``, or when the
    environment already sets malloc (module docstring).
    """
    if not sys.platform.startswith("linux") or any(name in os.environ for name in _USER_SETTINGS):
        return False
    import ctypes

    try:
        libc = ctypes.CDLL(None)
        mallopt = libc.mallopt
    except (OSError, AttributeError):
        return False
    if not hasattr(libc, "gnu_get_libc_version"):  # glibc's own: musl's mallopt does nothing
        return False
    return all(mallopt(parameter, value) == 1 for parameter, value in ALLOCATOR_SETTINGS)
