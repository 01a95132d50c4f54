"""The flume cases' figures, like the paper's (Figs. 7-10, 12-14): bed profiles over time,
D / D_final and D / L against t, speed-coloured snapshots of water and grains, the gate gauges
and the flushed ratio with its quadratic fit."""
import json
import tomllib
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import meshio  # noqa: E402
import numpy as np  # noqa: E402

from ..analysis.flume_gauges import (GAUGE_HALF_WIDTH_H, HOLE_THRESHOLD_D50,  # noqa: E402
                                    level_at, read_profiles, relative_error_norm,
                                    scour_series, settling_time)
from ..case.flume_schema import ScourSection  # noqa: E402
from ..analysis.references import MEASURED_SCOUR_DEPTH  # noqa: E402
from ..io.series import read_series_columns  # noqa: E402
from ..io.vtk import PvdSeries  # noqa: E402
from .plotting import save_figure  # noqa: E402

#: bed profiles drawn (evenly spread over the run) and snapshot times
PROFILE_CURVES = 6
SNAPSHOTS = 4
#: the flushing's gate gauges read again from the saved outputs at these distances
#: downstream of the gate [m] (the run's own gauge sits at geometry.gauge_offset)
STATION_OFFSETS = (0.0, 0.05, 0.10)
#: a 3D flume's snapshots show the particles this many spacings either side of its centre plane
SLICE_HALF_WIDTH_DX = 1.0


def _spread(values, count):
    values = list(values)
    if len(values) <= count:
        return values
    picks = np.linspace(0, len(values) - 1, count).round().astype(int)
    return [values[i] for i in picks]


def read_reference_profile(path) -> np.ndarray:
    """A measured bed profile, CSV with a header x,z: x from the bed's upstream edge and z the
    elevation relative to the initial bed level [m]."""
    data = np.loadtxt(path, delimiter=",", skiprows=1, ndmin=2)
    if data.shape[1] < 2:
        raise ValueError(f"reference profile '{path}': expected two columns x,z")
    return data[:, :2]


def plot_bed_profiles(run, case, out, reference=None):
    profiles = read_profiles(run / "profiles.csv")
    times = sorted(profiles)
    start = _bed_start(case)
    level = profiles[times[0]][1]
    fig, ax = plt.subplots(figsize=(8, 3.5))
    for t in _spread(times, PROFILE_CURVES):
        x, z = profiles[t]
        ax.plot(x - start, z, label=f"t = {t:.2f} s")
    title = "bed profiles"
    result = {}
    if reference is not None:
        ref = read_reference_profile(reference)
        x, z = profiles[times[-1]]
        eps = relative_error_norm(ref[:, 0], ref[:, 1], x - start, z - level)
        ax.plot(ref[:, 0], ref[:, 1], "ko", ms=3, label="measured")
        title += f"; Eq. 38 error norm at t = {times[-1]:.2f} s: {eps:.4f}"
        result["error_norm"] = eps
    ax.set_xlabel("x from the bed's upstream edge [m]")
    ax.set_ylabel("bed surface z [m]")
    ax.set_title(title)
    ax.legend(fontsize=7, ncol=2)
    return save_figure(fig, out / "bed_profiles.png"), result


def _bed_start(case):
    g = case["geometry"]
    if g["kind"] != "wall-jet":
        return 0.0
    thick = case["sph"]["wall_layers"] * case["sph"]["dx"]
    return g["reservoir_length"] + thick + g["apron_length"]


def smoothed_scour(run, case, s) -> dict:
    """The scour gauges of a run written before the bed was smoothed (series.csv without
    scour_depth_raw) read again from its profiles.csv with the case's window; others as they
    are."""
    if "scour_depth_raw" in s or not (run / "profiles.csv").exists():
        return s
    window = case.get("scour", {}).get("bed_smoothing_bins",
                                       ScourSection().bed_smoothing_bins)
    threshold = HOLE_THRESHOLD_D50 * case["grains"]["diameter"]
    return scour_series(read_profiles(run / "profiles.csv"), window, threshold,
                        _bed_start(case))


def scour_axis(lines: dict, reference_depth: float, styles: dict | None = None):
    """A figure of D(t) / D_final: `lines` maps a legend label to (time, depth [m]), with the
    measured D_final as a dashed line; `styles` gives a line's plot keywords by label."""
    styles = styles or {}
    fig, ax = plt.subplots(figsize=(6, 3.5))
    for label, (time, depth) in lines.items():
        ax.plot(time, np.asarray(depth) / reference_depth, label=label, **styles.get(label, {}))
    ax.axhline(1.0, color="k", ls="--", lw=0.8, label=f"measured D_final = {reference_depth} m")
    ax.set_xlabel("time [s]")
    ax.set_ylabel("D / D_final")
    ax.legend(fontsize=8)
    return fig


def plot_scour(s, out, reference_depth=MEASURED_SCOUR_DEPTH):
    raw = "raw bed profile"
    fig = scour_axis({raw: (s["time"], s["scour_depth_raw"]),
                      "smoothed bed": (s["time"], s["scour_depth"])}, reference_depth,
                     {raw: {"color": "0.6", "lw": 0.7}})
    first = save_figure(fig, out / "scour_depth.png")
    fig, ax = plt.subplots(figsize=(6, 3.5))
    ax.plot(s["time"], s["depth_to_length"])
    ax.set_xlabel("time [s]")
    ax.set_ylabel("D / L (scour hole depth / length)")
    return [first, save_figure(fig, out / "depth_to_length.png")]


def plot_gate_gauges(s, out):
    fig, ax = plt.subplots(figsize=(6, 3.5))
    ax.plot(s["time"], s["water_level_gate"], label="water level")
    ax.plot(s["time"], s["sediment_thickness_gate"], label="sediment thickness")
    ax.set_xlabel("time [s]")
    ax.set_ylabel("at the gate [m]")
    ax.legend()
    return save_figure(fig, out / "gate_gauges.png")


def plot_flushed_ratio(s, summary, out):
    fit = summary.get("reservoir_flushing", {}).get("flushed_ratio_fit", {})
    fig, ax = plt.subplots(figsize=(6, 3.5))
    t = np.asarray(s["time"])
    ax.plot(t, s["flushed_ratio"], "o", ms=3, label="V_water / V_sediment")
    if fit.get("a") is not None:
        ax.plot(t, np.polyval([fit["a"], fit["b"], fit["c"]], t), "k-",
                label=f"quadratic fit, R^2 = {fit['r2']:.3f}")
    ax.set_xlabel("time [s]")
    ax.set_ylabel("flushed water / sediment volume")
    ax.legend()
    return save_figure(fig, out / "flushed_ratio.png")


def station_gauges(run, case, offsets=STATION_OFFSETS) -> dict:
    """The water level and the resting sediment's top at stations `offsets` downstream of the
    gate, from the saved VTK outputs (the same gauges as the run's, analysis/flume_gauges.py):
    {offset: {"time", "water_level", "sediment_thickness"}}."""
    fluid = PvdSeries.read(run / "fluid.pvd").entries
    grains = dict(PvdSeries.read(run / "grains.pvd").entries)
    gate_x = case["geometry"]["reservoir_length"]
    h = case["sph"]["dx"] * case["sph"]["h_factor"]
    half = GAUGE_HALF_WIDTH_H * h
    d50 = case["grains"]["diameter"]
    result = {o: {"time": [], "water_level": [], "sediment_thickness": []} for o in offsets}
    for t, name in fluid:
        if t not in grains:
            continue
        water = meshio.read(run / name)
        sand = meshio.read(run / grains[t])
        wet = water.point_data["kind"] == 0
        resting = sand.point_data["contacts"] > 0
        for o in offsets:
            station = gate_x + o
            r = result[o]
            r["time"].append(t)
            r["water_level"].append(level_at(water.points[wet], station, half,
                                             0.5 * case["sph"]["dx"]))
            r["sediment_thickness"].append(level_at(
                sand.points[resting], station, max(half, 2 * d50),
                sand.point_data["radius"][resting]))
    return result


def plot_station_gauges(stations, out):
    """Water level and sediment thickness against t at each station; their table as CSV with
    the level's peak and the thickness's settling time."""
    fig, (top, bottom) = plt.subplots(2, 1, figsize=(6, 5.5), sharex=True)
    lines = ["offset_m,time_s,water_level_m,sediment_thickness_m"]
    for o, r in stations.items():
        top.plot(r["time"], r["water_level"], label=f"gate + {o:.2f} m")
        bottom.plot(r["time"], r["sediment_thickness"], label=f"gate + {o:.2f} m")
        lines += [f"{o:.4g},{t:.6g},{w:.6g},{z:.6g}" for t, w, z in
                  zip(r["time"], r["water_level"], r["sediment_thickness"])]
    top.set_ylabel("water level [m]")
    bottom.set_ylabel("sediment thickness [m]")
    bottom.set_xlabel("time [s]")
    top.legend(fontsize=8)
    (out / "gate_stations.csv").write_text("\n".join(lines) + "\n")
    return save_figure(fig, out / "gate_stations.png")


def station_facts(stations) -> dict:
    """Per station: the water level's peak and its time, the thickness's settling time."""
    facts = {}
    for o, r in stations.items():
        t, level = np.asarray(r["time"]), np.asarray(r["water_level"])
        if len(t) == 0:
            continue
        facts[f"{o:.3g}"] = {"water_level_peak": float(level.max()),
                             "time_of_level_peak": float(t[int(np.argmax(level))]),
                             "sediment_thickness_final": float(r["sediment_thickness"][-1]),
                             "sediment_settled_after": settling_time(t, r["sediment_thickness"])}
    return facts


def centreline_slice(points, case, half_width):
    """The rows of `points` within half_width of a 3D flume's centre plane y = tank_depth / 2
    (all of them in 2D)."""
    if case["case"]["dim"] != 3:
        return np.ones(len(points), bool)
    return np.abs(points[:, 1] - 0.5 * case["geometry"]["tank_depth"]) <= half_width


def plot_flume_snapshots(run, case, out):
    """Water and grains coloured by speed at a few output times; in 3D the slice of
    SLICE_HALF_WIDTH_DX particle spacings either side of the centre plane."""
    fluid = PvdSeries.read(run / "fluid.pvd").entries
    grains = dict(PvdSeries.read(run / "grains.pvd").entries)
    frames = _spread(fluid, SNAPSHOTS)
    if not frames:
        return None
    half = SLICE_HALF_WIDTH_DX * case["sph"]["dx"]
    where = f", |y - y_centre| <= {half:g} m" if case["case"]["dim"] == 3 else ""
    fig, axes = plt.subplots(len(frames), 1, figsize=(9, 2.2 * len(frames)), squeeze=False)
    for ax, (t, name) in zip(axes[:, 0], frames):
        water = meshio.read(run / name)
        cut = centreline_slice(water.points, case, half)
        speed = np.linalg.norm(water.point_data["velocity"][cut], axis=1)
        sc = ax.scatter(water.points[cut, 0], water.points[cut, 2], c=speed, s=1, cmap="Blues",
                        vmin=0)
        if t in grains:
            sand = meshio.read(run / grains[t])
            cut = centreline_slice(sand.points, case, half)
            ax.scatter(sand.points[cut, 0], sand.points[cut, 2], s=0.3, cmap="autumn",
                       c=np.linalg.norm(sand.point_data["velocity"][cut], axis=1), vmin=0)
        ax.set_aspect("equal")
        ax.set_title(f"t = {t:.2f} s{where}", fontsize=9)
        fig.colorbar(sc, ax=ax, label="water speed [m/s]")
    return save_figure(fig, out / "flume_snapshots.png")


def plot_flume_3d(run, out):
    """The last output of a 3D flume in perspective: the grains coloured by their height, the
    water as faint points (the same VTK files that ParaView opens through fluid.pvd and
    grains.pvd)."""
    fluid = PvdSeries.read(run / "fluid.pvd").entries
    grains = dict(PvdSeries.read(run / "grains.pvd").entries)
    if not fluid or fluid[-1][0] not in grains:
        return None
    t, name = fluid[-1]
    water = meshio.read(run / name).points
    sand = meshio.read(run / grains[t]).points
    fig = plt.figure(figsize=(10, 4))
    ax = fig.add_axes((0.0, 0.0, 1.0, 0.92), projection="3d")
    ax.scatter(water[:, 0], water[:, 1], water[:, 2], s=1, c="tab:blue", alpha=0.15,
               depthshade=False, label="water")
    ax.scatter(sand[:, 0], sand[:, 1], sand[:, 2], s=0.5, c=sand[:, 2], cmap="copper",
               depthshade=False, label="grains")
    span = np.ptp(np.vstack([water, sand]), axis=0)
    # the slab's width and height drawn at least a fifth of its length, so that they read
    ax.set_box_aspect(np.maximum(span, 0.2 * span.max()), zoom=1.5)
    ax.view_init(elev=25, azim=-60)
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.set_zlabel("z [m]")
    ax.set_title(f"t = {t:.2f} s: {len(sand):,} grains (darker: deeper), "
                 f"{len(water):,} water particles")
    return save_figure(fig, out / "flume_3d.png")


def plot_scour_comparison(runs: dict, out, reference_depth=MEASURED_SCOUR_DEPTH):
    """D(t) / D_final of several wall-jet runs on one axis; `runs` maps a label to a series
    (columns time, scour_depth)."""
    fig = scour_axis({label: (s["time"], s["scour_depth"]) for label, s in runs.items()},
                     reference_depth)
    return save_figure(fig, out / "scour_compare.png")


def run_label(run: Path, case: dict) -> str:
    """A run as a legend names it: its directory, dimension and preset."""
    return f"{Path(run).name} ({case['case']['dim']}D, {case['case'].get('preset') or 'file'})"


def compared_scour(run: Path, case: dict, s: dict, others, out) -> Path:
    """scour_compare.png: this wall-jet run's D(t) with those of the run directories `others`."""
    runs = {run_label(run, case): smoothed_scour(run, case, s)}
    for other in map(Path, others):
        if not (other / "series.csv").exists():
            raise FileNotFoundError(f"'{other}' (--compare) is not a run directory "
                                    "(no series.csv)")
        other_case = tomllib.loads((other / "case.toml").read_text())
        if other_case["geometry"]["kind"] != "wall-jet":
            raise FileNotFoundError(f"'{other}' (--compare) is not a wall-jet run")
        label = run_label(other, other_case)
        while label in runs:  # two directories of one name: the legend keeps both
            label += "'"
        runs[label] = smoothed_scour(other, other_case, read_series_columns(other / "series.csv"))
    return plot_scour_comparison(runs, out)


def flume_figures(run: Path, case: dict, s: dict, out: Path, reference=None) -> list:
    summary = json.loads((run / "summary.json").read_text()) \
        if (run / "summary.json").exists() else {}
    figures = []
    if (run / "profiles.csv").exists():
        fig, result = plot_bed_profiles(run, case, out, reference)
        figures.append(fig)
        if result:
            (out / "error_norm.json").write_text(json.dumps(result, indent=2))
    if case["geometry"]["kind"] == "wall-jet":
        figures += plot_scour(smoothed_scour(run, case, s), out)
    else:
        figures += [plot_gate_gauges(s, out), plot_flushed_ratio(s, summary, out)]
        if (run / "fluid.pvd").exists() and (run / "grains.pvd").exists():
            stations = station_gauges(run, case)
            figures.append(plot_station_gauges(stations, out))
            (out / "gate_stations.json").write_text(json.dumps(station_facts(stations),
                                                               indent=2))
    if (run / "fluid.pvd").exists() and (run / "grains.pvd").exists():
        snap = plot_flume_snapshots(run, case, out)
        if snap:
            figures.append(snap)
        if case["case"]["dim"] == 3:
            view = plot_flume_3d(run, out)
            if view:
                figures.append(view)
    return figures
