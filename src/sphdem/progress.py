"""Progress of a long run: simulated time, wall time, steps per second and, once the rate is
known, the ETA.

On a terminal it is a live rich progress bar; otherwise a plain line goes to stderr every
LOG_INTERVAL seconds, so batch logs show it too. With a log path, the same lines also go to that
file (the run directory's progress.log), terminal or not."""
import sys
import time
from pathlib import Path

from rich.console import Console
from rich.progress import BarColumn, TextColumn
from rich.progress import Progress as RichProgress

LOG_INTERVAL = 10.0
#: the rate (and so the ETA) is measured from the first step on, once this much wall time has
#: passed: the first step carries the JIT compilation and would make any earlier ETA wrong
RATE_WINDOW_SECONDS = 2.0
#: the live bar is redrawn at most this often [s]
BAR_REFRESH_SECONDS = 0.2


class Progress:
    def __init__(self, end_time: float, enabled: bool = True, start_time: float = 0.0,
                 log_path: Path | None = None):
        self.end_time = end_time
        self.enabled = enabled
        self.start_wall = time.perf_counter()
        self.start_time = start_time
        self.last_bar = self.last_log = self.start_wall
        self.first = None  # (wall, t, step) at the first update: the rate is measured from it
        self.bar = None
        self.log = open(log_path, "a", encoding="utf-8") if log_path is not None else None
        if enabled and sys.stderr.isatty():
            self.bar = RichProgress(TextColumn("t = {task.fields[t]:.4f} s"), BarColumn(),
                                    TextColumn("{task.fields[info]}"),
                                    console=Console(stderr=True), transient=False)
            self.task = self.bar.add_task("run", total=end_time, t=start_time, info="")
            self.bar.start()

    def eta(self, now: float, t: float) -> float | None:
        """Seconds to end_time at the rate since the first step; None while it is not known."""
        if self.first is None:
            return None
        wall0, t0, _ = self.first
        if now - wall0 < RATE_WINDOW_SECONDS or t <= t0:
            return None
        return (self.end_time - t) * (now - wall0) / (t - t0)

    def line(self, t: float, step: int, dt: float, detail: str = "", now: float | None = None) -> str:
        now = time.perf_counter() if now is None else now
        wall = now - self.start_wall
        eta = self.eta(now, t)
        eta_text = "ETA --" if eta is None else f"ETA {eta:.1f} s"
        rate = 0.0
        if self.first is not None and now > self.first[0]:
            rate = (step - self.first[2]) / (now - self.first[0])
        return (f"step {step}  dt {dt:.3g} s{detail}  wall {wall:.1f} s  {eta_text}  "
                f"{rate:.1f} steps/s")

    def update(self, t: float, step: int, dt: float, detail: str = "") -> None:
        """detail: extra text after the step, e.g. the grain step and the sub-step ratio."""
        now = time.perf_counter()
        if self.first is None:
            self.first = (now, t, step)
        if not (self.enabled or self.log):
            return
        text = None
        if self.bar is not None and now - self.last_bar > BAR_REFRESH_SECONDS:
            text = self.line(t, step, dt, detail, now)
            self.bar.update(self.task, completed=min(t, self.end_time), t=t, info=text)
            self.last_bar = now
        if now - self.last_log >= LOG_INTERVAL:
            text = f"[sphdem] t = {t:.4f} / {self.end_time:g} s  " + \
                self.line(t, step, dt, detail, now)
            if self.enabled and self.bar is None:
                print(text, file=sys.stderr, flush=True)
            if self.log is not None:
                self.log.write(text + "\n")
                self.log.flush()
            self.last_log = now

    def close(self) -> None:
        if self.bar is not None:
            self.bar.stop()
        if self.log is not None:
            self.log.close()
