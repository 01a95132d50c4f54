"""Progress of a long run: simulated time, wall time, ETA and steps per second.

On a terminal it is a rich progress bar; otherwise a plain line goes to stderr every
LOG_INTERVAL seconds, so batch logs show it too."""
import sys
import time

from rich.console import Console
from rich.progress import BarColumn, TextColumn
from rich.progress import Progress as RichProgress

LOG_INTERVAL = 10.0


class Progress:
    def __init__(self, end_time: float, enabled: bool = True, start_time: float = 0.0):
        self.end_time = end_time
        self.enabled = enabled
        self.start_wall = time.perf_counter()
        self.start_time = start_time
        self.last_log = self.start_wall
        self.steps0 = None
        self.bar = None
        if enabled and sys.stderr.isatty():
            self.bar = RichProgress(TextColumn("t = {task.fields[t]:.4f} s"), BarColumn(),
                                    TextColumn("{task.fields[info]}"),
                                    console=Console(stderr=True), transient=False)
            self.task = self.bar.add_task("run", total=end_time, t=start_time, info="")
            self.bar.start()

    def line(self, t: float, step: int, dt: float, detail: str = "") -> str:
        wall = time.perf_counter() - self.start_wall
        done = max(t - self.start_time, 1e-300)
        eta = wall * (self.end_time - t) / done if t > self.start_time else float("nan")
        rate = (step - self.steps0) / wall if wall > 0 and self.steps0 is not None else 0.0
        return (f"step {step}  dt {dt:.3g} s{detail}  wall {wall:.1f} s  ETA {eta:.1f} s  "
                f"{rate:.1f} steps/s")

    def update(self, t: float, step: int, dt: float, detail: str = "") -> None:
        """detail: extra text after the step, e.g. the grain step and the sub-step ratio."""
        if not self.enabled:
            return
        if self.steps0 is None:
            self.steps0 = step - 1
        now = time.perf_counter()
        if self.bar is not None:
            if now - self.last_log > 0.2:
                self.bar.update(self.task, completed=min(t, self.end_time), t=t,
                                info=self.line(t, step, dt, detail))
                self.last_log = now
        elif now - self.last_log >= LOG_INTERVAL:
            print(f"[sphdem] t = {t:.4f} / {self.end_time:g} s  " + self.line(t, step, dt, detail),
                  file=sys.stderr, flush=True)
            self.last_log = now

    def close(self) -> None:
        if self.bar is not None:
            self.bar.stop()
