"""Timing helper shared by the benchmark scripts: CPU time, median of repeats."""

from __future__ import annotations

import statistics
import time


def cpu(fn, repeats: int):
    """Median CPU seconds of ``fn()`` over ``repeats`` calls, and the last result."""
    times, out = [], None
    for _ in range(max(1, repeats)):
        t0 = time.process_time()
        out = fn()
        times.append(time.process_time() - t0)
    return statistics.median(times), out
