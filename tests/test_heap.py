"""railvti.heap: after retain_freed_memory a large block comes from the heap and stays."""

import os
import platform
import subprocess
import sys

import pytest

# a process with Dask's worker setting, which fixes glibc's thresholds at their
# defaults: a 20 MB block is mapped on its own (and unmapped when freed) before the
# call, and taken from the heap (where the next block reuses it) after it
SCRIPT = """
import ctypes
import numpy as np
from railvti.heap import retain_freed_memory

sbrk = ctypes.CDLL(None).sbrk
sbrk.restype = ctypes.c_void_p

def in_heap(x):
    for line in open("/proc/self/maps"):
        if line.rstrip().endswith("[heap]"):
            lo, hi = (int(a, 16) for a in line.split()[0].split("-"))
            return lo <= x.ctypes.data < hi
    return False

before = in_heap(np.ones(2_500_000))
ok = retain_freed_memory()
first = np.ones(2_500_000)
where, address, top = in_heap(first), first.ctypes.data, sbrk(0)
del first
# the freed block at the heap's top is kept (not trimmed) and served again
kept = sbrk(0) == top
print(before, ok, where, kept, np.ones(2_500_000).ctypes.data == address)
"""


@pytest.mark.skipif(platform.libc_ver()[0] != "glibc", reason="glibc's mallopt")
def test_a_large_block_comes_from_the_heap_and_is_reused_after_the_call():
    env = dict(os.environ, MALLOC_TRIM_THRESHOLD_="65536")
    out = subprocess.run(
        [sys.executable, "-c", SCRIPT],
        env=env,
        capture_output=True,
        text=True,
        check=True,
        timeout=120,
    )
    assert out.stdout.split() == ["False", "True", "True", "True", "True"]
