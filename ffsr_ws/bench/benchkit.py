# SPDX-License-Identifier: Apache-2.0
# Copyright 2026 The ffsr authors
"""
Shared set-up of the benchmark scripts.

One BLAS thread, ffsr_core on the path, the nodes' allocator setting (ffsr_core.allocator: the
peak memory is what a node's process holds), median timing, peak memory and a line describing
the machine.

Import it before numpy: the thread settings only act on a BLAS not yet loaded.
"""

import os

# One core: the figures must not depend on how many BLAS threads the machine offers.
for _variable in ('OMP_NUM_THREADS', 'OPENBLAS_NUM_THREADS', 'MKL_NUM_THREADS'):
    os.environ[_variable] = '1'

from pathlib import Path  # noqa: E402
import platform  # noqa: E402
import resource  # noqa: E402
import statistics  # noqa: E402
import sys  # noqa: E402
import time  # noqa: E402

try:
    import ffsr_core  # noqa: F401
except ImportError:  # run from a source checkout without the workspace installed
    sys.path.insert(0, str(Path(__file__).resolve().parents[1] / 'src' / 'ffsr_core'))

from ffsr_core.allocator import return_freed_memory  # noqa: E402

return_freed_memory()


def median_time(run, repeats: int):
    """(median wall time in s over ``repeats`` calls of ``run()``, the last result)."""
    times, result = [], None
    for _ in range(max(1, repeats)):
        start = time.perf_counter()
        result = run()
        times.append(time.perf_counter() - start)
    return statistics.median(times), result


def peak_mb() -> float:
    """Return this process's peak resident memory so far, MB (Linux: ru_maxrss in kB)."""
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024


def machine_description() -> str:
    """CPU model, Python and numpy versions, for quoting figures with their machine."""
    import numpy as np

    cpu = platform.processor() or 'unknown CPU'
    try:
        with open('/proc/cpuinfo') as f:
            cpu = next((line.split(':', 1)[1].strip() for line in f
                        if line.startswith('model name')), cpu)
    except OSError:
        pass
    return (f'{cpu}, {os.cpu_count()} cores, Python {platform.python_version()}, '
            f'numpy {np.__version__}, 1 BLAS thread')
