"""The reservoir flushing's table for docs/validation.md: the gate gauges of series.csv every
INTERVAL seconds, with the stations that `sphdem report RUN` reads again from the outputs
(report/gate_stations.csv, when present), and the summary's facts.

    python benchmarks/flushing_table.py RUN [INTERVAL]
"""
import csv
import json
import sys
from pathlib import Path


def rows_every(rows, interval, key="time"):
    picked, next_time = [], 0.0
    for row in rows:
        t = float(row[key])
        if t >= next_time - 1e-6:
            picked.append(row)
            next_time += interval
    return picked


def stations(run: Path) -> dict:
    """{(offset, time rounded to 1e-4 s): (level, thickness)} from report/gate_stations.csv."""
    path = run / "report" / "gate_stations.csv"
    if not path.exists():
        return {}
    out = {}
    with path.open() as f:
        for row in csv.DictReader(f):
            key = (round(float(row["offset_m"]), 3), round(float(row["time_s"]), 4))
            out[key] = (float(row["water_level_m"]), float(row["sediment_thickness_m"]))
    return out


if __name__ == "__main__":
    run = Path(sys.argv[1])
    interval = float(sys.argv[2]) if len(sys.argv) > 2 else 0.25
    with (run / "series.csv").open() as f:
        series = list(csv.DictReader(f))
    at = stations(run)
    print("| t [s] | level at the gate [m] | sediment at the gate [m] | level at gate + 0.05 m "
          "| sediment at gate + 0.05 m | flushed water [l/m] | flushed sediment [cm^3/m] "
          "| V_water / V_sediment | wall guard corrections |")
    print("|---|---|---|---|---|---|---|---|---|")
    for row in rows_every(series, interval):
        t = float(row["time"])
        down = at.get((0.05, round(t, 4)))
        down_text = f"{down[0]:.4f} | {down[1]:.4f}" if down else "- | -"
        ratio = row["flushed_ratio"]
        ratio_text = "-" if ratio in ("", "nan") else f"{float(ratio):.1f}"
        print(f"| {t:.2f} | {float(row['water_level_gate']):.4f} | "
              f"{float(row['sediment_thickness_gate']):.4f} | {down_text} | "
              f"{1e3 * float(row['flushed_water_volume']):.2f} | "
              f"{1e6 * float(row['flushed_sediment_volume']):.0f} | {ratio_text} | "
              f"{row.get('fluid_wall_corrections', '-')} |")
    # "settles after about 1 s", as numbers: the trend and scatter of the thickness at the gate
    # before and after 1 s (least-squares slopes)
    import numpy as np
    t = np.array([float(r["time"]) for r in series])
    thickness = np.array([float(r["sediment_thickness_gate"]) for r in series])
    for lo, hi in ((0.0, 1.0), (1.0, t[-1] + 1e-9), (2.0, t[-1] + 1e-9)):
        pick = (t >= lo) & (t <= hi)
        if pick.sum() >= 3:
            slope = np.polyfit(t[pick], thickness[pick], 1)[0]
            print(f"sediment at the gate, {lo:.1f}-{min(hi, t[-1]):.2f} s: slope "
                  f"{1e3 * slope:+.1f} mm/s, mean {1e3 * thickness[pick].mean():.1f} mm, "
                  f"std {1e3 * thickness[pick].std():.1f} mm, "
                  f"range {1e3 * thickness[pick].min():.1f}-{1e3 * thickness[pick].max():.1f} mm")
    last = series[-1]
    print(f"\nlast row: t = {float(last['time']):.4f} s, step {last['step']}, "
          f"wall {float(last['wall_time']):.0f} s, outflow {last['outflow_count']} of "
          f"{int(last['n_fluid']) + int(last['outflow_count'])} water particles")
    summary = run / "summary.json"
    if summary.exists():
        facts = json.loads(summary.read_text())
        print(json.dumps(facts.get("reservoir_flushing", {}), indent=1))
        print("wall time", facts.get("wall_time"), "timings", facts.get("timings"))
    facts = run / "report" / "gate_stations.json"
    if facts.exists():
        print(facts.read_text())
