"""series.csv: one row per output time, appended and flushed as the run goes."""
import csv
from pathlib import Path


class SeriesWriter:
    def __init__(self, path: Path, columns: list[str], resume_step: int | None = None):
        self.path = Path(path)
        self.columns = columns
        if resume_step is not None and self.path.exists():
            rows = read_series(self.path)
            keep = [r for r in rows if int(float(r["step"])) <= resume_step]
            self._rewrite(keep)
        else:
            self._rewrite([])

    def _rewrite(self, rows):
        with open(self.path, "w", newline="") as fh:
            # rows of a run restarted by a version with more gauges: nan where none was written
            w = csv.DictWriter(fh, fieldnames=self.columns, extrasaction="ignore", restval="nan")
            w.writeheader()
            for r in rows:
                w.writerow(r)

    def append(self, row: dict) -> None:
        with open(self.path, "a", newline="") as fh:
            w = csv.DictWriter(fh, fieldnames=self.columns, extrasaction="ignore")
            w.writerow({k: (f"{v:.10g}" if isinstance(v, float) else v) for k, v in row.items()})


def read_series(path) -> list[dict]:
    with open(path, newline="") as fh:
        return list(csv.DictReader(fh))


def read_series_columns(path) -> dict:
    """series.csv as {column: list of floats}."""
    rows = read_series(path)
    if not rows:
        return {}
    return {k: [float(r[k]) for r in rows] for k in rows[0]}
