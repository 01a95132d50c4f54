"""The D(t) table of a wall-jet run (docs/validation.md): scour depth, D / D_final, hole length,
D / L and the deepest point at chosen times, and the slope of D in each second, from the
run's series.csv."""
import sys

import numpy as np

from sphdem.analysis.references import MEASURED_SCOUR_DEPTH
from sphdem.io.series import read_series_columns

if __name__ == "__main__":
    run = sys.argv[1]
    step = float(sys.argv[2]) if len(sys.argv) > 2 else 0.25
    s = {k: np.asarray(v) for k, v in read_series_columns(f"{run}/series.csv").items()}
    print("| t [s] | D [mm] | D / D_final | L [mm] | D / L | x of the deepest point [mm] |")
    print("|---|---|---|---|---|---|")
    for t in np.arange(0.0, s["time"][-1] + 1e-9, step):
        i = int(np.argmin(np.abs(s["time"] - t)))
        print(f"| {s['time'][i]:.2f} | {1e3 * s['scour_depth'][i]:.1f} | "
              f"{s['scour_depth'][i] / MEASURED_SCOUR_DEPTH:.2f} | "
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
