"""The command line's allocator settings (hcobs/_allocator.py).

Each check runs in a fresh interpreter (the settings are process-wide). The reference is
the kernel's own count of page faults (``getrusage``): a 16 MB array allocated again
after one was freed reuses the kept pages (no fault) with the settings, and faults its
pages in again without them (glibc's defaults hand the block back). No timing is asserted.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys

import pytest

from hcobs._allocator import keep_freed_memory

_FAULTS = """
import json, resource, sys
import numpy as np
from hcobs._allocator import keep_freed_memory
applied = keep_freed_memory() if sys.argv[1] == "on" else False
faults = []
for size in (2_000_000, 2_500_000):  # 16 then 20 MB: a new, larger block each time
    np.ones(size).sum()
    before = resource.getrusage(resource.RUSAGE_SELF).ru_minflt
    np.ones(size).sum()  # the same size again, after the first was freed
    faults.append(resource.getrusage(resource.RUSAGE_SELF).ru_minflt - before)
print(json.dumps({"applied": applied, "faults": faults}))
"""


def _faults(mode: str, env=None) -> dict:
    result = subprocess.run(
        [sys.executable, "-c", _FAULTS, mode], capture_output=True, text=True, env=env
    )
    assert result.returncode == 0, result.stderr
    return json.loads(result.stdout)


def _glibc() -> bool:
    import ctypes

    try:
        libc = ctypes.CDLL(None)
    except OSError:
        return False
    return sys.platform.startswith("linux") and hasattr(libc, "gnu_get_libc_version")


@pytest.mark.skipif(not _glibc(), reason="the settings are glibc's (Linux); elsewhere a no-op")
def test_freed_blocks_are_reused_without_faults():
    env = {k: v for k, v in os.environ.items() if not k.startswith(("MALLOC_", "GLIBC_TUN"))}
    on, off = _faults("on", env), _faults("off", env)
    assert on["applied"] is True
    assert on["faults"] == [0, 0]  # the kept pages, reused
    assert sum(off["faults"]) > 0  # glibc's defaults: the 20 MB block is faulted in again


def test_a_users_own_malloc_settings_stand(monkeypatch):
    monkeypatch.setenv("MALLOC_TRIM_THRESHOLD_", "131072")
    assert keep_freed_memory() is False
