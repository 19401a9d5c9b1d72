# SPDX-License-Identifier: Apache-2.0
# Copyright 2026 The ffsr authors
"""
The allocator setting of the nodes and benchmarks: large arrays freed leave the process.

Each case runs in a fresh interpreter (this one's heap holds whatever the other tests left):
one large array freed, which makes glibc raise its mmap threshold, then arrays of a few MB,
the size of a fine grid's search states, allocated and freed while a smaller one allocated after
them is still in use. With the setting the resident
memory returns to where it was; glibc's own behaviour is measured beside it, so that the test
shows the setting is what makes the difference.
"""

import os
import subprocess
import sys

from ffsr_core.allocator import return_freed_memory
import pytest

PROGRAM = """
import sys
import numpy as np
if sys.argv[1] == 'set':
    from ffsr_core.allocator import return_freed_memory
    assert return_freed_memory()

def resident_mb():
    with open('/proc/self/statm') as f:
        return int(f.read().split()[1]) * 4096 / 2 ** 20

before = resident_mb()
big = np.ones(20 * 2 ** 20 // 8)
del big
arrays = [np.ones(4 * 2 ** 20 // 8) for _ in range(10)]
kept = np.ones(200 * 1024 // 8)   # allocated after them, still in use
del arrays
print(resident_mb() - before)
"""


def resident_growth(mode: str) -> float:
    """MB of resident memory the program keeps after its arrays are freed, in ``mode``."""
    # glibc's own tunables would decide the case before the program does.
    env = {k: v for k, v in os.environ.items()
           if not k.startswith('MALLOC_') and k != 'GLIBC_TUNABLES'}
    done = subprocess.run([sys.executable, '-c', PROGRAM, mode], capture_output=True, text=True,
                          timeout=120, env=env)
    assert done.returncode == 0, done.stderr
    return float(done.stdout)


@pytest.mark.skipif(not sys.platform.startswith('linux') or not return_freed_memory(),
                    reason='glibc on Linux only (mallopt, /proc)')
def test_arrays_freed_return_their_memory_with_the_setting():
    assert resident_growth('set') < 5.0
    # Without it glibc keeps them in its heap: the difference is the setting's.
    assert resident_growth('default') > 30.0
