"""Work over blocks of poses, on every core for big batches.

numpy releases the GIL inside its loops, and the compiled kernels
(:mod:`robot._kernels`, :mod:`robot._ik_kernels`) release it altogether, so
threads scale: :func:`run_blocks` is what ``fkine``, ``jacob0``, ``ikine`` and
``ikine_LM`` of a stack use.

>>> seen = []
>>> run_blocks(10, lambda lo, hi: seen.append((lo, hi)), min_parallel=100, chunk=4)
>>> seen
[(0, 4), (4, 8), (8, 10)]
"""

from __future__ import annotations

import os
from collections.abc import Callable
from concurrent.futures import ThreadPoolExecutor

__all__ = ["run_blocks"]

MAX_THREADS = 8


def run_blocks(N: int, work: Callable[[int, int], None], min_parallel: int, chunk: int) -> None:
    """Run ``work(lo, hi)`` over blocks of ``chunk`` of ``range(N)``, on all cores for ``N >= min_parallel``."""
    def run(lo: int, hi: int) -> None:
        for start in range(lo, hi, chunk):
            work(start, min(start + chunk, hi))

    workers = min(os.cpu_count() or 1, MAX_THREADS)
    if N < min_parallel or workers < 2:
        run(0, N)
        return
    # one contiguous share per thread, each a multiple of the block size
    share = -(-N // (workers * chunk)) * chunk
    bounds = [(lo, min(lo + share, N)) for lo in range(0, N, share)]
    with ThreadPoolExecutor(max_workers=len(bounds)) as pool:
        for future in [pool.submit(run, lo, hi) for lo, hi in bounds]:
            future.result()
