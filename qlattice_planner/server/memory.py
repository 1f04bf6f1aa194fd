"""Give freed memory back to the system (glibc), so a big map leaves no resident trace.

glibc serves large allocations with ``mmap`` and returns them on ``free`` — but after
the first such free it raises its mmap threshold to that size (up to 32 MB), so the
*next* 25 MB map array comes from the heap and stays resident after it is freed (a
5000 x 5000 map left the node 150 MB larger after a 4 x 8 map replaced it).
:func:`fixed_mmap_threshold` pins the threshold at glibc's default 128 KiB (what
``MALLOC_MMAP_THRESHOLD_`` does), :func:`trim` returns free heap pages. Both are
no-ops where glibc is absent. Only the node pins the threshold: in a planning process
every simulation temporary above 128 KiB would become an mmap/munmap pair with fresh
page faults, which is the wrong trade for simulation work; the planning processes only
trim after a new map. The node does not trim: ``malloc_trim`` holds the allocator's lock
while it walks the heap, and a 5 ms timer on the executor was then up to 100 ms late
(with the pinned threshold the big arrays go back without it).
"""

from __future__ import annotations

import ctypes
import ctypes.util

#: glibc's mallopt parameter number of M_MMAP_THRESHOLD, and its default value.
M_MMAP_THRESHOLD = -3
MMAP_THRESHOLD_BYTES = 128 * 1024


def _libc():
    name = ctypes.util.find_library("c")
    if name is None:
        return None
    try:
        libc = ctypes.CDLL(name)
        return libc if hasattr(libc, "mallopt") and hasattr(libc, "malloc_trim") else None
    except OSError:
        return None


def fixed_mmap_threshold() -> bool:
    """Pin glibc's mmap threshold; True when it was set."""
    libc = _libc()
    return bool(libc is not None and libc.mallopt(M_MMAP_THRESHOLD, MMAP_THRESHOLD_BYTES))


def trim() -> None:
    """Return free heap memory to the system."""
    libc = _libc()
    if libc is not None:
        libc.malloc_trim(0)
