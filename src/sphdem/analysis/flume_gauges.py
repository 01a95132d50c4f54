"""Gauges of the flume cases (docs/paper_model.md 6): the bed surface from the grains, the scour hole
(depth, length, position) for the wall jet; the water level, sediment thickness and flushed
volumes at the gate for the reservoir flushing. Each function takes arrays, so that the report
can apply it to saved states too."""
import csv
from pathlib import Path

import numpy as np

from ..case.flume_layout import FlumeLayout
from ..coupling.laws import fluid_side_volume
from ..state import FLUID

#: bed profile bins are this many largest grain diameters wide
PROFILE_BIN_DIAMETERS = 2.0
#: a bin belongs to the scour hole when it lies this many d50 below its initial level
HOLE_THRESHOLD_D50 = 1.0
#: the gate gauges look this many smoothing lengths either side of their station
GAUGE_HALF_WIDTH_H = 1.0
#: a gauge has settled once it stays within this share of its mean over the last
#: SETTLED_WINDOW seconds of the run
SETTLED_TOLERANCE = 0.1
SETTLED_WINDOW = 1.0

WALL_JET_GAUGES = ["scour_depth", "hole_length", "depth_to_length", "scour_x",
                   "scour_depth_raw"]
FLUSHING_GAUGES = ["water_level_gate", "sediment_thickness_gate", "flushed_water_volume",
                   "flushed_sediment_volume", "flushed_ratio"]


def bed_profile(pos, radius, in_contact, edges, floor_z, y_edges=None,
                y_columns=None) -> np.ndarray:
    """The bed surface per x bin: the highest grain top (z + radius) of the grains that touch
    another grain or a wall (suspended grains do not count); the floor where a bin holds none.
    In 3D the column tops of the y bins `y_columns` (default all) are averaged over y."""
    tops = pos[:, 2] + radius
    keep = in_contact & (pos[:, 0] >= edges[0]) & (pos[:, 0] < edges[-1])
    ix = np.digitize(pos[keep, 0], edges) - 1
    ny = 1 if y_edges is None else len(y_edges) - 1
    iy = np.zeros_like(ix) if y_edges is None else \
        np.clip(np.digitize(pos[keep, 1], y_edges) - 1, 0, ny - 1)
    column = np.full((len(edges) - 1, ny), -np.inf)
    np.maximum.at(column, (ix, iy), tops[keep])
    column = np.where(np.isfinite(column), column, floor_z)
    return column[:, slice(None) if y_columns is None else y_columns].mean(axis=1)


def centreline_columns(count: int) -> np.ndarray:
    """The y bins on a flume's centreline among `count` across its width: the middle one of an
    odd count, the middle two of an even one (the centre line is their common edge)."""
    middle = count // 2
    return np.array([middle] if count % 2 else [middle - 1, middle])


def running_median(values, window: int) -> np.ndarray:
    """Each bin's value replaced by the median over it and (window - 1) / 2 bins either side; at
    the ends the window is cut short. A single-bin gap in the bed's top layer (one grain missing
    from a bin 2 diameters wide reads as a pit one grain deep) does not survive a window of 3 or
    more; a hole wider than half the window does."""
    values = np.asarray(values, float)
    half = window // 2
    if half == 0 or len(values) == 0:
        return values.copy()
    return np.array([np.median(values[max(0, i - half):i + half + 1])
                     for i in range(len(values))])


def scour_hole(depth, centres, threshold):
    """(D, L, x of the deepest point) from the depth below the initial level per bin: D the
    largest depth, L the length of the run of bins deeper than `threshold` around it."""
    if len(depth) == 0 or depth.max() <= threshold:
        return max(float(depth.max(initial=0.0)), 0.0), 0.0, float("nan")
    deepest = int(np.argmax(depth))
    below = depth > threshold
    lo = deepest
    while lo > 0 and below[lo - 1]:
        lo -= 1
    hi = deepest
    while hi < len(depth) - 1 and below[hi + 1]:
        hi += 1
    width = centres[1] - centres[0] if len(centres) > 1 else 0.0
    return float(depth[deepest]), float((hi - lo + 1) * width), float(centres[deepest])


def scour_gauges(raw_depth, centres, window: int, threshold, bed_start) -> dict:
    """The wall jet's gauges from the depth below the initial bed per bin: D, L and the deepest
    point's distance from the bed's upstream edge, read off the depth smoothed over `window`
    bins, and D of the raw profile."""
    d, length, x = scour_hole(running_median(raw_depth, window), centres, threshold)
    return {"scour_depth": d, "hole_length": length,
            "depth_to_length": d / length if length > 0 else 0.0,
            "scour_x": x - bed_start,
            "scour_depth_raw": max(float(np.max(raw_depth, initial=0.0)), 0.0)}


def scour_series(profiles: dict, window: int, threshold, bed_start) -> dict:
    """The wall jet's gauges at each time of a profiles.csv (as read_profiles gives it),
    measured from its first profile: a finished run's scour read again with another window."""
    times = sorted(profiles)
    _, initial = profiles[times[0]]
    rows = [scour_gauges(initial - profiles[t][1], profiles[t][0], window, threshold, bed_start)
            for t in times]
    out = {key: np.array([r[key] for r in rows]) for key in rows[0]}
    out["time"] = np.array(times)
    return out


def level_at(pos, station, half_width, top_offset, floor_z=0.0) -> float:
    """The highest point near x = station (a free surface or a sediment top), above the floor;
    0 where nothing is there."""
    near = np.abs(pos[:, 0] - station) <= half_width
    if not near.any():
        return 0.0
    tops = pos[near, 2] + (top_offset[near] if np.ndim(top_offset) else top_offset)
    return float(tops.max() - floor_z)


def settling_time(t, y, tolerance=SETTLED_TOLERANCE, window=SETTLED_WINDOW):
    """The earliest time from which y stays within `tolerance` x its mean over the last `window`
    seconds (None when the run is shorter than twice the window, or y never settles)."""
    t, y = np.asarray(t, float), np.asarray(y, float)
    ok = np.isfinite(y)
    t, y = t[ok], y[ok]
    if len(t) < 2 or t[-1] - t[0] < 2 * window:
        return None
    final = y[t >= t[-1] - window].mean()
    outside = np.flatnonzero(np.abs(y - final) > tolerance * abs(final))
    if len(outside) == 0:
        return float(t[0])
    last = outside[-1]
    return float(t[last + 1]) if last + 1 < len(t) else None


def quadratic_fit(t, y) -> dict:
    """Least-squares y = a t^2 + b t + c over the finite points, with its R^2."""
    t, y = np.asarray(t, float), np.asarray(y, float)
    ok = np.isfinite(t) & np.isfinite(y)
    if ok.sum() < 4:
        return {"a": None, "b": None, "c": None, "r2": None, "points": int(ok.sum())}
    coef = np.polyfit(t[ok], y[ok], 2)
    residual = y[ok] - np.polyval(coef, t[ok])
    spread = ((y[ok] - y[ok].mean()) ** 2).sum()
    r2 = 1.0 - (residual**2).sum() / spread if spread > 0 else 1.0
    return {"a": float(coef[0]), "b": float(coef[1]), "c": float(coef[2]), "r2": float(r2),
            "points": int(ok.sum())}


class FlumeGauges:
    """The gauges of one flume run. The initial bed profile (the level scour is measured from)
    is taken from the state the case builds at t = 0, so a restarted run measures from the same
    level."""

    def __init__(self, sim):
        case = sim.case
        self.kind = case.geometry.kind
        self.lay = FlumeLayout(case)
        self.h = case.smoothing_length
        self.dx = case.sph.dx
        self.d50 = case.grains.diameter
        width = PROFILE_BIN_DIAMETERS * case.grains.largest_diameter
        # the wall jet's profile spans the sand pit, the flushing's the whole flume
        lo, hi = (self.lay.bed_start, self.lay.bed_end) if self.kind == "wall-jet" \
            else (0.0, self.lay.end_x)
        n = max(1, int(round((hi - lo) / width)))
        self.edges = np.linspace(lo, hi, n + 1)
        self.centres = 0.5 * (self.edges[1:] + self.edges[:-1])
        self.y_edges = self.y_columns = None
        if case.case.dim == 3:
            ny = max(1, int(round(self.lay.depth / width)))
            self.y_edges = np.linspace(0.0, self.lay.depth, ny + 1)
            if case.scour.across == "centreline":
                self.y_columns = centreline_columns(ny)
        self.slab = case.coupling.slab(self.d50)
        self.smoothing_bins = case.scour.bed_smoothing_bins
        self.initial = self.profile(sim)

    def names(self) -> list:
        return WALL_JET_GAUGES if self.kind == "wall-jet" else FLUSHING_GAUGES

    def profile(self, sim) -> np.ndarray:
        system = sim.grains
        g = system.grains
        return bed_profile(g.pos, g.radius, system.contact_count > 0, self.edges,
                           self.lay.pit_floor, self.y_edges, self.y_columns)

    def values(self, sim) -> dict:
        if self.kind == "wall-jet":
            return scour_gauges(self.initial - self.profile(sim), self.centres,
                                self.smoothing_bins, HOLE_THRESHOLD_D50 * self.d50,
                                self.lay.bed_start)
        return self._flushing(sim)

    def _flushing(self, sim) -> dict:
        p = sim.particles
        fluid = p.kind == FLUID
        g = sim.grains.grains
        station = self.lay.gate_x + sim.case.geometry.gauge_offset
        half = GAUGE_HALF_WIDTH_H * self.h
        resting = sim.grains.contact_count > 0
        rho0 = sim.case.fluid.rest_density
        past = p.pos[:, 0] > self.lay.gate_x
        water = (float(p.mass[fluid & past].sum()) + sim.outflow_mass + sim.drained_mass) / rho0
        grain_volume = fluid_side_volume(g.volume, self.slab, sim.dim)
        sediment = float(grain_volume[g.pos[:, 0] > self.lay.gate_x].sum())
        return {"water_level_gate": level_at(p.pos[fluid], station, half, 0.5 * self.dx),
                "sediment_thickness_gate": level_at(g.pos[resting], station,
                                                    max(half, 2 * self.d50), g.radius[resting]),
                "flushed_water_volume": water, "flushed_sediment_volume": sediment,
                "flushed_ratio": water / sediment if sediment > 0 else float("nan")}

    def write_profile(self, path: Path, sim) -> None:
        """Append this output's bed profile to profiles.csv (time,x,bed_z)."""
        new = not path.exists()
        with path.open("a", newline="") as fh:
            writer = csv.writer(fh)
            if new:
                writer.writerow(["time", "x", "bed_z"])
            for x, z in zip(self.centres, self.profile(sim)):
                writer.writerow([f"{sim.time:.10g}", f"{x:.10g}", f"{z:.10g}"])


def truncate_profiles(path: Path, time: float) -> None:
    """A restarted run drops the profiles written after the checkpoint it continues from."""
    if not path.exists():
        return
    lines = path.read_text().splitlines()
    keep = lines[:1] + [ln for ln in lines[1:] if float(ln.split(",")[0]) <= time * (1 + 1e-12)]
    path.write_text("\n".join(keep) + "\n")


def flume_summary(kind: str, series_path: Path, reference_depth: float) -> dict:
    """Headline results from series.csv: the scour hole's final and peak values against the
    measured D_final, or the flushed ratio's quadratic fit."""
    with series_path.open() as fh:
        rows = list(csv.DictReader(fh))
    t = np.array([float(r["time"]) for r in rows])
    if kind == "wall-jet":
        depth = np.array([float(r["scour_depth"]) for r in rows])
        final = rows[-1]
        return {"scour_depth_final": float(depth[-1]), "scour_depth_peak": float(depth.max()),
                "time_of_peak": float(t[int(np.argmax(depth))]),
                "hole_length_final": float(final["hole_length"]),
                "depth_to_length_final": float(final["depth_to_length"]),
                "measured_depth_final": reference_depth,
                "depth_error": float(depth[-1] / reference_depth - 1.0)}
    ratio = np.array([float(r["flushed_ratio"]) for r in rows])
    level = np.array([float(r["water_level_gate"]) for r in rows])
    thickness = np.array([float(r["sediment_thickness_gate"]) for r in rows])
    return {"flushed_ratio_fit": quadratic_fit(t, ratio),
            "water_level_gate_peak": float(level.max()),
            "time_of_level_peak": float(t[int(np.argmax(level))]),
            "sediment_thickness_gate_final": float(thickness[-1]),
            "sediment_thickness_settled_after": settling_time(t, thickness)}


def relative_error_norm(x_measured, z_measured, x_model, z_model) -> float:
    """Eq. 38: eps_Y = sqrt(sum (dY_i)^2 / sum Y_i^2) over the N measured points of the scour
    hole, Y_i the measured bed elevation (relative to the initial level) and dY_i the model's
    elevation, interpolated at x_i, minus Y_i."""
    x_measured = np.asarray(x_measured, float)
    y = np.asarray(z_measured, float)
    model = np.interp(x_measured, np.asarray(x_model, float), np.asarray(z_model, float))
    return float(np.sqrt(((model - y) ** 2).sum() / (y**2).sum()))


def read_profiles(path: Path) -> dict:
    """profiles.csv as {time: (x, bed_z)}."""
    data = np.loadtxt(path, delimiter=",", skiprows=1, ndmin=2)
    out = {}
    for t in np.unique(data[:, 0]):
        rows = data[data[:, 0] == t]
        out[float(t)] = (rows[:, 1], rows[:, 2])
    return out
