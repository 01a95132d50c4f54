"""Wall-clock time per phase, for the log, summary.json and the benchmarks."""
import time
from collections import defaultdict
from contextlib import contextmanager


class PhaseTimers:
    def __init__(self):
        self.seconds = defaultdict(float)

    @contextmanager
    def __call__(self, phase: str):
        start = time.perf_counter()
        try:
            yield
        finally:
            self.seconds[phase] += time.perf_counter() - start

    def add(self, phase: str, seconds: float) -> None:
        """For hot loops, where a context manager's overhead would show (a one-grain sub-step)."""
        self.seconds[phase] += seconds

    def per_step(self, steps: int) -> dict:
        return {k: v / max(steps, 1) for k, v in self.seconds.items()}

    def as_dict(self) -> dict:
        return {k: round(v, 4) for k, v in self.seconds.items()}
