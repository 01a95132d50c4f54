"""`sphdem report DIR`: PNG figures from a run directory (series, gauges, profiles, snapshot)."""
import json
import tomllib
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import meshio  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.collections import PatchCollection  # noqa: E402
from matplotlib.patches import Circle  # noqa: E402

from ..analysis.references import (biviscous_channel_velocity,  # noqa: E402
                                   bingham_channel_velocity, couette_startup_velocity,
                                   front_error_vs_martin_moyce, martin_moyce_1952,
                                   papanastasiou_channel_velocity, poiseuille_velocity)
from ..io.series import read_series_columns  # noqa: E402
from ..io.vtk import PvdSeries  # noqa: E402
from .plotting import save_figure  # noqa: E402


def plot_series(s, out):
    fig, axes = plt.subplots(3, 1, figsize=(7, 8), sharex=True)
    axes[0].plot(s["time"], s["kinetic_energy"], label="kinetic")
    axes[0].plot(s["time"], np.array(s["potential_energy"]) - s["potential_energy"][0],
                 label="potential - initial")
    axes[0].set_ylabel("energy [J (per m in 2D)]")
    axes[0].legend()
    axes[1].plot(s["time"], s["max_speed"])
    axes[1].set_ylabel("max speed [m/s]")
    axes[2].semilogy(s["time"], np.maximum(s["dt"], 1e-300))
    axes[2].set_ylabel("dt [s]")
    axes[2].set_xlabel("time [s]")
    return save_figure(fig, out / "series.png")


def plot_dam_break(s, case, out):
    a = case["geometry"]["column_width"]
    g = abs(case["gravity"]["z"])
    error, _ = front_error_vs_martin_moyce(s["time"], s["front_x"], a, g)
    ref = martin_moyce_1952()
    fig, ax = plt.subplots(figsize=(6, 4))
    ax.plot(np.array(s["time"]) * np.sqrt(2 * g / a), np.array(s["front_x"]) / a, label="sphdem")
    ax.plot(ref[:, 0], ref[:, 1], "ko", label="Martin & Moyce 1952")
    ax.set_xlabel("T = t sqrt(2g/a)")
    ax.set_ylabel("Z = front / a")
    ax.set_title(f"surge front; mean relative error (T <= 3) = {100 * error:.1f}%")
    ax.set_xlim(0, max(3.5, ref[ref[:, 0] <= np.max(s["time"]) * np.sqrt(2 * g / a), 0].max(initial=0)))
    ax.set_ylim(1, None)
    ax.legend()
    return save_figure(fig, out / "front.png")


def plot_profile(run, case, out):
    """The channel's u(z) against its analytic profile: Couette start-up at the run's end time
    (a sliding top wall), Bingham with the regularised model's own profile (bi-viscous with
    rheology.max_viscosity), or Poiseuille."""
    z, u = np.loadtxt(run / "profile.csv", delimiter=",", skiprows=1).T
    g = case["geometry"]
    d = g["half_width"]
    zz = np.linspace(-d, d, 201)
    rho, mu = case["fluid"]["rest_density"], case["fluid"]["viscosity"]
    fig, ax = plt.subplots(figsize=(5, 4))
    rheology = case["rheology"]
    if g.get("wall_speed", 0.0) > 0.0:
        time = json.loads((run / "summary.json").read_text())["time"]
        exact = couette_startup_velocity(zz, d, g["wall_speed"], mu / rho, time)
        ax.set_title(f"Couette start-up, t = {time:.3g} s")
    elif rheology["model"] == "bingham":
        G = rho * g["body_force"]
        bound = rheology.get("max_viscosity")
        exact = bingham_channel_velocity(zz, d, G, mu, rheology["yield_stress"])
        if bound is not None:  # the bi-viscous fluid is the analytic one; Bingham for scale
            ax.plot(exact, zz, "k:", label="Bingham")
            exact = biviscous_channel_velocity(zz, d, G, mu, rheology["yield_stress"], bound)
        ax.plot(papanastasiou_channel_velocity(zz, d, G, mu, rheology["yield_stress"],
                                               rheology["regularisation"], bound), zz, "k--",
                label=f"regularised, m = {rheology['regularisation']:g} s")
    else:
        exact = poiseuille_velocity(zz, d, g["body_force"], mu / rho)
    ax.plot(exact, zz, "k-", label="analytic")
    ax.plot(u, z, "o", ms=4, label=f"sphdem ({case['sph']['viscous_operator']})")
    ax.set_xlabel("u [m/s]")
    ax.set_ylabel("z [m]")
    ax.legend()
    return save_figure(fig, out / "profile.png")


def last_frame(run, set_name):
    """(time, mesh, speed) of the last VTK output of a particle set, or None."""
    pvd = PvdSeries.read(run / f"{set_name}.pvd")
    if not pvd.entries:
        return None
    t, name = pvd.entries[-1]
    mesh = meshio.read(run / name)
    return t, mesh, np.linalg.norm(mesh.point_data["velocity"], axis=1)


def plot_snapshot(run, out):
    frame = last_frame(run, "fluid")
    if frame is None:
        return None
    t, mesh, speed = frame
    fig, ax = plt.subplots(figsize=(8, 4))
    sc = ax.scatter(mesh.points[:, 0], mesh.points[:, 2], c=speed, s=2, cmap="viridis")
    bpvd = PvdSeries.read(run / "boundary.pvd")
    if bpvd.entries:
        b = meshio.read(run / bpvd.entries[-1][1])
        ax.scatter(b.points[:, 0], b.points[:, 2], c="0.6", s=1)
    fig.colorbar(sc, ax=ax, label="speed [m/s]")
    ax.set_aspect("equal")
    ax.set_title(f"t = {t:.3f} s")
    return save_figure(fig, out / "snapshot.png")


GRAIN_GAUGE_PLOTS = {"grain-impact": ("grain_vz", "grain vertical velocity [m/s]"),
                     "incline": ("grain_us", "speed down the slope [m/s]"),
                     "column-collapse": ("runout_ratio", "(L - L0)/L0"),
                     "bed": ("porosity", "porosity")}


def plot_grain_series(s, kind, out):
    fig, axes = plt.subplots(3, 1, figsize=(7, 8), sharex=True)
    for key in ("grain_kinetic_energy", "grain_rotational_energy", "grain_elastic_energy"):
        axes[0].plot(s["time"], s[key], label=key.replace("grain_", "").replace("_", " "))
    axes[0].plot(s["time"], np.array(s["grain_potential_energy"]) - s["grain_potential_energy"][0],
                 label="potential - initial")
    axes[0].set_ylabel("grain energy [J]")
    axes[0].legend(fontsize=8)
    axes[1].semilogy(s["time"], np.maximum(s["grain_max_speed"], 1e-12))
    axes[1].set_ylabel("max grain speed [m/s]")
    key, label = GRAIN_GAUGE_PLOTS.get(kind, ("contacts_per_grain", "contacts per grain"))
    axes[2].plot(s["time"], s[key])
    axes[2].set_ylabel(label)
    axes[2].set_xlabel("time [s]")
    return save_figure(fig, out / "grain_series.png")


def plot_grain_snapshot(run, out):
    frame = last_frame(run, "grains")
    if frame is None:
        return None
    t, mesh, speed = frame
    fig, ax = plt.subplots(figsize=(8, 4))
    circles = PatchCollection([Circle((p[0], p[2]), r) for p, r in
                               zip(mesh.points, mesh.point_data["radius"])], array=speed,
                              cmap="viridis", lw=0)
    ax.add_collection(circles)
    ax.autoscale_view()
    fig.colorbar(circles, ax=ax, label="speed [m/s]")
    ax.set_aspect("equal")
    ax.set_title(f"grains (x-z), t = {t:.3f} s")
    return save_figure(fig, out / "grain_snapshot.png")


def make_report(run: Path, reference=None, compare=()) -> list[Path]:
    """Every figure that the run directory's outputs allow; returns their paths. `compare`:
    other wall-jet run directories whose scour depth D(t) is drawn with this run's."""
    run = Path(run)
    if (run / "sweep.csv").exists() and not (run / "series.csv").exists():
        from .sweep import plot_sweep

        return plot_sweep(run)
    if not (run / "series.csv").exists():
        raise FileNotFoundError(f"'{run}' is not a run directory (no series.csv)")
    out = run / "report"
    out.mkdir(exist_ok=True)
    case = tomllib.loads((run / "case.toml").read_text())
    s = read_series_columns(run / "series.csv")
    kind = case["geometry"]["kind"]
    figures = [plot_series(s, out)] if kind not in GRAIN_GAUGE_PLOTS else []
    if "grain_kinetic_energy" in s:
        figures.append(plot_grain_series(s, kind, out))
        snap = plot_grain_snapshot(run, out)
        if snap:
            figures.append(snap)
    if kind == "dam-break" and "front_x" in s:
        figures.append(plot_dam_break(s, case, out))
    if kind == "channel" and (run / "profile.csv").exists():
        figures.append(plot_profile(run, case, out))
    if kind in ("wall-jet", "reservoir-flushing"):
        from .report_flume import flume_figures

        figures += flume_figures(run, case, s, out, reference)
        if compare and kind == "wall-jet":
            from .report_flume import compared_scour

            figures.append(compared_scour(run, case, s, compare, out))
    if (run / "fluid.pvd").exists():
        snap = plot_snapshot(run, out)
        if snap:
            figures.append(snap)
    return figures
