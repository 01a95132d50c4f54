"""Two runs of one case side by side (a CPU and a GPU run, benchmarks/gpu_session.sh): for each
column of series.csv, the largest difference over the run relative to the column's largest
value, and the summary's steps and wall-guard count.

    python benchmarks/compare_runs.py RUN_A RUN_B"""
import json
import sys
from pathlib import Path

import numpy as np

from sphdem.io.series import read_series_columns

#: columns that are timings, not results
TIMINGS = ("wall_time", "steps_per_second")


def main(argv) -> int:
    a, b = (Path(d) for d in argv[:2])
    rows_a, rows_b = read_series_columns(a / "series.csv"), read_series_columns(b / "series.csv")
    count = min(len(rows_a["time"]), len(rows_b["time"]))
    print(f"{a} against {b}: {len(rows_a['time'])} and {len(rows_b['time'])} rows, "
          f"compared over the first {count}")
    for column, values in rows_a.items():
        if column in TIMINGS or column not in rows_b:
            continue
        x = np.asarray(values[:count], float)
        y = np.asarray(rows_b[column][:count], float)
        scale = max(float(np.nanmax(np.abs(x), initial=0.0)), 1e-300)
        print(f"  {column:32s} max |a - b| / max |a| = {np.nanmax(np.abs(x - y), initial=0.0) / scale:.3g}")
    for run in (a, b):
        summary = json.loads((run / "summary.json").read_text())
        print(f"  {run}: steps {summary.get('steps')}, status {summary.get('status')}, "
              f"wall-guard corrections {summary.get('fluid_wall_corrections')}")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
