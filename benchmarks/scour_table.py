"""The D(t) table of a wall-jet run (docs/validation.md): scour depth of the smoothed and of the
raw bed profile, D / D_final, hole length, D / L and the deepest point at chosen times, and the
slope of D in each second.

    python benchmarks/scour_table.py RUN [STEP] [WINDOW]

WINDOW (odd, bins) reads the gauges again from profiles.csv with that smoothing window; without
it they come from series.csv (a run older than the smoothing is read again with the case's)."""
import sys
import tomllib
from pathlib import Path

import numpy as np

from sphdem.analysis.flume_gauges import HOLE_THRESHOLD_D50, read_profiles, scour_series
from sphdem.analysis.references import MEASURED_SCOUR_DEPTH
from sphdem.io.series import read_series_columns
from sphdem.app.report_flume import _bed_start, smoothed_scour

if __name__ == "__main__":
    run = Path(sys.argv[1])
    step = float(sys.argv[2]) if len(sys.argv) > 2 else 0.25
    case = tomllib.loads((run / "case.toml").read_text())
    if len(sys.argv) > 3:
        s = scour_series(read_profiles(run / "profiles.csv"), int(sys.argv[3]),
                         HOLE_THRESHOLD_D50 * case["grains"]["diameter"], _bed_start(case))
    else:
        s = smoothed_scour(run, case, {k: np.asarray(v) for k, v in
                                       read_series_columns(run / "series.csv").items()})
    print("| t [s] | D [mm] | D / D_final | D raw [mm] | L [mm] | D / L "
          "| x of the deepest point [mm] |")
    print("|---|---|---|---|---|---|---|")
    for t in np.arange(0.0, s["time"][-1] + 1e-9, step):
        i = int(np.argmin(np.abs(s["time"] - t)))
        print(f"| {s['time'][i]:.2f} | {1e3 * s['scour_depth'][i]:.1f} | "
              f"{s['scour_depth'][i] / MEASURED_SCOUR_DEPTH:.2f} | "
              f"{1e3 * s['scour_depth_raw'][i]:.1f} | "
              f"{1e3 * s['hole_length'][i]:.0f} | {s['depth_to_length'][i]:.2f} | "
              f"{1e3 * s['scour_x'][i]:.0f} |")
    # how fast the hole deepens in each second (a least-squares slope): "rises fast in the first
    # second and levels off after about 2 s" as numbers
    print()
    print("| window [s] | slope of D [mm/s] | mean D [mm] |")
    print("|---|---|---|")
    for start in np.arange(0.0, s["time"][-1], 1.0):
        window = (s["time"] >= start) & (s["time"] <= start + 1.0)
        if window.sum() > 2:
            slope = np.polyfit(s["time"][window], s["scour_depth"][window], 1)[0]
            print(f"| {start:.0f}-{min(start + 1.0, s['time'][-1]):.2f} | {1e3 * slope:.1f} | "
                  f"{1e3 * s['scour_depth'][window].mean():.1f} |")
