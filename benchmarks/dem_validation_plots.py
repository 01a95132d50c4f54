"""Figures of the DEM verification cases for docs/validation.md (same settings as the tests).

    python benchmarks/dem_validation_plots.py [out_dir]
"""
import csv
import math
import sys
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.collections import PatchCollection  # noqa: E402
from matplotlib.patches import Circle  # noqa: E402

import sphdem  # noqa: E402
from sphdem.dem.laws import contact_duration, dashpot_coefficient, restitution_damping_factor  # noqa: E402
from sphdem.io.checkpoint import latest_valid_checkpoint, read_checkpoint  # noqa: E402

IMG = Path("docs/img")
G = 9.81


def rows(out):
    with open(out / "series.csv") as f:
        data = list(csv.DictReader(f))
    return {k: np.array([float(r[k]) for r in data]) for k in data[0]}


def run(name, out, *overrides):
    case = sphdem.load_case(name, list(overrides) + ["output.progress=false"])
    return sphdem.run_case(case, out, overwrite=True), rows(out)


def impact(root):
    fig, ax = plt.subplots(figsize=(5, 3.4))
    lines = []
    for e in (0.3, 0.6, 0.9):
        summary, s = run("grain-impact", root / f"impact{e}", "gravity.z=0", f"dem.restitution={e}",
                         "geometry.impact_speed=0.5", "geometry.drop_height=1e-5",
                         "dem.dt_factor=0.002", "time.end=4e-4", "time.output_interval=2e-6",
                         "output.vtk=false")
        ax.plot(s["time"] * 1e3, s["grain_vz"], label=f"e = {e}")
        case = sphdem.load_case("grain-impact")
        r = 0.5 * case.grains.diameter
        m = case.grains.density * 4 / 3 * math.pi * r**3
        tc = contact_duration(m, 1000.0, dashpot_coefficient(restitution_damping_factor(e), m, 1000.0))
        f = summary["final"]
        lines.append(f"| {e} | {f['grain_vz'] / 0.5:.4f} ({f['grain_vz'] / 0.5 / e - 1:+.2%}) | "
                     f"{tc * 1e6:.2f} us | {f['contact_time'] * 1e6:.2f} us "
                     f"({f['contact_time'] / tc - 1:+.2%}) |")
    ax.set_xlabel("t [ms]")
    ax.set_ylabel("vertical velocity [m/s]")
    ax.legend()
    fig.tight_layout()
    fig.savefig(IMG / "grain_impact.png", dpi=120)
    print("| e | measured e (error) | analytic t_c | measured t_c (error) |\n|---|---|---|---|")
    print("\n".join(lines))


def incline(root):
    fig, ax = plt.subplots(figsize=(5, 3.4))
    for angle, mu, rotation, kind in ((20, 0.6, False, "stick"), (40, 0.3, False, "slide"),
                                      (50, 0.2, True, "slide"), (20, 0.6, True, "roll")):
        summary, s = run("incline", root / f"incline{angle}{rotation}", f"geometry.angle={angle}",
                         f"dem.friction={mu}", f"dem.rotation={str(rotation).lower()}",
                         "time.end=0.05", "output.vtk=false", "time.output_interval=0.002")
        th = math.radians(angle)
        a = {"stick": 0.0, "slide": G * (math.sin(th) - mu * math.cos(th)),
             "roll": 5 / 7 * G * math.sin(th)}[kind]
        label = f"{angle} deg, mu {mu}, rotation {'on' if rotation else 'off'}: {kind}"
        p = ax.plot(s["time"], s["grain_us"], "o", ms=3, label=label)
        ax.plot(s["time"], a * s["time"], "-", color=p[0].get_color(), lw=0.8)
        measured = summary["final"]["grain_ax"]
        err = "" if a == 0 else f" ({measured / a - 1:+.2%})"
        print(f"| {angle} | {mu} | {'on' if rotation else 'off'} | {kind} | {a:.4f} | "
              f"{measured:.4f}{err} |")
    ax.set_xlabel("t [s]")
    ax.set_ylabel("speed down the slope [m/s]")
    ax.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(IMG / "incline.png", dpi=120)


def draw_grains(ax, pos, radius, color):
    patches = [Circle((x, z), r) for (x, _, z), r in zip(pos, radius)]
    coll = PatchCollection(patches, array=color, cmap="viridis", lw=0)
    ax.add_collection(coll)
    ax.set_aspect("equal")
    ax.autoscale_view()
    return coll


def column(root):
    out = root / "column"
    summary, s = run("column-collapse", out, "time.end=0.8", "output.vtk=true",
                     "time.output_interval=0.1")
    from sphdem.io.vtk import PvdSeries
    import meshio

    pvd = PvdSeries.read(out / "grains.pvd")
    fig, axes = plt.subplots(3, 1, figsize=(7, 4.6), sharex=True)
    for ax, (t, name) in zip(axes, [pvd.entries[0], pvd.entries[2], pvd.entries[-1]]):
        mesh = meshio.read(out / name)
        speed = np.linalg.norm(mesh.point_data["velocity"], axis=1)
        draw_grains(ax, mesh.points, mesh.point_data["radius"], speed)
        ax.set_title(f"t = {t:.2f} s", fontsize=8)
        ax.set_ylim(0, 0.055)
    axes[-1].set_xlabel("x [m]")
    fig.tight_layout()
    fig.savefig(IMG / "column_collapse_snapshots.png", dpi=120)
    print("column:", summary["final"]["runout_ratio"], summary["final"]["final_height"])


def bed(root):
    out = root / "bed"
    summary, s = run("bed", out, "geometry.bed_length=0.06", "geometry.bed_height=0.02",
                     "time.end=0.005", "output.vtk=false")
    arrays, _, _ = read_checkpoint(latest_valid_checkpoint(out / "checkpoints"))
    g = arrays["grains"]
    fig, ax = plt.subplots(figsize=(7, 2.8))
    coll = draw_grains(ax, g["pos"], g["radius"], 2 * g["radius"] * 1e3)
    fig.colorbar(coll, ax=ax, label="d [mm]")
    ax.set_title(f"2D bed, {summary['n_grains']} grains, porosity "
                 f"{summary['grains']['porosity']:.3f}", fontsize=9)
    fig.tight_layout()
    fig.savefig(IMG / "bed.png", dpi=120)
    print("bed:", summary["grains"])


if __name__ == "__main__":
    root = Path(sys.argv[1] if len(sys.argv) > 1 else "runs/dem-validation")
    IMG.mkdir(parents=True, exist_ok=True)
    for f in (impact, incline, column, bed):
        f(root)
