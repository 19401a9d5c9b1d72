# SPDX-License-Identifier: Apache-2.0
# Copyright 2026 The ffsr authors
"""
The process's memory allocator: arrays freed go back to the operating system.

glibc's malloc serves a block of 128 KiB or more by a mapping of its own, returned when the
block is freed, but it raises that threshold (up to 32 MiB) to the size of each such block
freed, and its heap then keeps up to twice the threshold free at its top. A planner process
allocates and frees arrays of a few MB per query and per layer built (search states,
distance transforms), so after the first ones they come from the heap and stay resident:
at 0.005 rad 50-130 MB more than the arrays alive, and different from run to run
(ffsr_ws/bench/bench_fine_grid.py). A fixed threshold keeps every large array mapped and
returned when freed, in the same time. The nodes (ffsr_nodes.parameters.run) and the
benchmarks (which measure what a planner process holds) set it.
"""

import ctypes

# mallopt's parameter number for the mmap threshold (glibc's malloc.h).
_M_MMAP_THRESHOLD = -3
# glibc's default threshold, fixed: setting it stops the raising.
MMAP_THRESHOLD = 128 * 1024


def return_freed_memory() -> bool:
    """
    Fix glibc's mmap threshold at MMAP_THRESHOLD bytes (module doc).

    Whether it was set: False on a C library without mallopt (musl, macOS), where nothing
    changes.
    """
    try:
        mallopt = ctypes.CDLL(None).mallopt
    except (OSError, AttributeError):
        return False
    mallopt.argtypes, mallopt.restype = (ctypes.c_int, ctypes.c_int), ctypes.c_int
    return bool(mallopt(_M_MMAP_THRESHOLD, MMAP_THRESHOLD))
