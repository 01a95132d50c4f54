"""The timing of the *_ab.py scripts: blocks of calls in one process, reported as the median
and the minimum of the blocks' time per call (the minimum is the least disturbed)."""
import time

import numpy as np


def report_calls(label: str, what: str, call, blocks: int, calls: int, extra: str = "") -> None:
    """Time `blocks` blocks of `calls` calls of call(); print ms per call."""
    times = []
    for _ in range(blocks):
        start = time.perf_counter()
        for _ in range(calls):
            call()
        times.append((time.perf_counter() - start) / calls * 1e3)
    print(f"{label} {what} ms: median {np.median(times):.3f}  min {min(times):.3f}{extra}")
