"""Figures and numbers of the coupling's verification cases for docs/validation.md (the same
settings as tests/verification/test_coupling.py).

    python benchmarks/coupling_validation_plots.py [--no-3d]
"""
import csv
import json
import math
import sys
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

import sphdem  # noqa: E402
from sphdem.analysis.references import (closure_slip, richardson_zaki_exponent,  # noqa: E402
                                        terminal_velocity)

IMG = Path("docs/img")
G = 9.81
SETTLING = {"Re0.5": (0.1e-3, 1.3e-3), "Re10": (0.4e-3, 2.0e-3), "Re100": (0.85e-3, 1.0e-3)}
SPACING = {"Re0.5": (5.0, 5.0), "Re10": (3.0, 3.0), "Re100": (3.0, 2.0)}  # as the tests


def settling(dim, label):
    d, mu = SETTLING[label]
    u_t = terminal_velocity(d, mu, 2650.0)
    spacing = SPACING[label][dim - 2] * d
    width = max(30 * d, 12 * spacing) if dim == 2 else 10 * spacing
    width = round(width / spacing) * spacing
    relax = u_t / (G * 1650.0 / 2650.0)
    settle, window = (6.0, 4.0) if 1000.0 * u_t * d / mu < 50 else (4.0, 2.0)
    end = (settle + window) * relax
    h = 1.3 * spacing
    release = max(1.35 * width, u_t * end + 6.0 * h)
    case = sphdem.load_case({
        "case": {"dim": dim},
        "geometry": {"kind": "settling-grain", "tank_width": width, "tank_depth": width,
                     "water_height": max(1.6 * width, release + 4.0 * h),
                     "release_height": release},
        "grains": {"diameter": d}, "fluid": {"viscosity": mu},
        "sph": {"dx": spacing, "viscous_operator": "morris"}, "time": {"end": 1.0}})
    sim = sphdem.Simulation(case)
    t, v, s = [], [], []
    while sim.time < end:
        sim.advance()
        g = sim.grains.grains
        t.append(sim.time)
        v.append(-g.vel[0, 2])
        s.append(sim.coupling.per_grain("u_bar")[0, 2] - g.vel[0, 2])
    t = np.array(t)
    late = t >= settle * relax  # the window the test averages over
    return dict(t=t, speed=np.array(v), slip=np.array(s), u_t=u_t, re=1000.0 * u_t * d / mu,
                mean_speed=float(np.mean(np.array(v)[late])),
                mean_slip=float(np.mean(np.array(s)[late])))


def settling_figure(results):
    fig, axes = plt.subplots(1, len(results), figsize=(4.2 * len(results), 3.2), squeeze=False)
    for ax, (dim, runs) in zip(axes[0], results.items()):
        for label, r in runs.items():
            line, = ax.plot(r["t"] / r["t"][-1], r["speed"] / r["u_t"], label=f"{label}: speed")
            ax.plot(r["t"] / r["t"][-1], r["slip"] / r["u_t"], "--", color=line.get_color(),
                    label=f"{label}: slip")
        ax.axhline(1.0, color="k", lw=0.8)
        ax.axhspan(0.97, 1.03, color="0.9")
        ax.set_xlabel("t / t_end (t_end = 10 u_t/g' below Re 50, 6 u_t/g' above)")
        ax.set_ylabel("u / u_t (Schiller-Naumann)")
        ax.set_title(f"{dim}D settling grain")
        ax.set_ylim(0, 1.25)
        ax.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(IMG / "settling_grain.png", dpi=120)


def suspension(phi):
    case = sphdem.load_case({
        "case": {"dim": 2},
        "geometry": {"kind": "hindered-settling", "box_width": 0.012, "box_height": 0.024,
                     "volume_fraction": phi, "suspension_height": 0.9},
        "grains": {"diameter": 0.3e-3},
        "sph": {"dx": 1.2e-3, "h_factor": 1.2, "viscous_operator": "morris"},
        "time": {"end": 1.0}})
    sim = sphdem.Simulation(case)
    g = sim.grains.grains
    c = sim.coupling
    samples, t, mean_v = [], [], []
    while sim.time < 0.04:
        sim.advance()
        free = (sim.grains.contact_count == 0) & (g.pos[:, 2] > 0.1 * 0.024)
        t.append(sim.time)
        mean_v.append(-g.vel[free, 2].mean())
        if sim.time >= 0.01:
            buoyancy = c.buoyancy[free, 2] / (g.volume[free] * G)  # as the grains feel it
            u_bar, mu_bar = c.per_grain("u_bar"), c.per_grain("mu_bar")
            samples.append(((u_bar[free, 2] - g.vel[free, 2]).mean(), c.porosity[free].mean(),
                            mu_bar[free].mean(), buoyancy.mean()))
    slip, eps, mu, rho_b = np.mean(samples, axis=0)
    predicted = closure_slip(eps, rho_b, mu, 0.3e-3, 2650.0)
    # the mixture's weight: rho_f + phi (rho_s - rho_f) with the displaced water taken off the
    # water's weight (the default), rho_f + phi rho_s without (the water fills all space)
    solid = 2650.0 - 1000.0 if case.coupling.displaced_weight else 2650.0
    theory_rho_b = 1000.0 + (1.0 - eps) * solid
    u_t = terminal_velocity(0.3e-3, 1e-3, 2650.0)
    re = 1000.0 * u_t * 0.3e-3 / 1e-3
    rz = u_t * (1.0 - phi) ** richardson_zaki_exponent(re)
    return dict(phi=phi, slip=slip, porosity=eps, viscosity=mu, buoyancy_density=rho_b,
                closure=predicted, closure_theory=closure_slip(eps, theory_rho_b, mu, 0.3e-3,
                                                               2650.0),
                richardson_zaki=rz, error=slip / predicted - 1.0, rz_distance=slip / rz - 1.0,
                t=np.array(t), mean_speed=np.array(mean_v))


def suspension_figure(runs):
    fig, (a, b) = plt.subplots(1, 2, figsize=(9, 3.4))
    for r in runs:
        a.plot(r["t"], r["mean_speed"], label=f"phi = {r['phi']}")
        a.axhline(r["closure"], ls="--", color=a.lines[-1].get_color(), lw=0.8)
    a.set_xlabel("t [s]")
    a.set_ylabel("mean settling speed of free grains [m/s]")
    a.legend(fontsize=8)
    phis = [r["phi"] for r in runs]
    b.plot(phis, [r["slip"] for r in runs], "o-", label="sphdem: mean slip")
    b.plot(phis, [r["closure"] for r in runs], "s--", label="closure balance (measured grad P)")
    b.plot(phis, [r["richardson_zaki"] for r in runs], "^:", label="Richardson-Zaki")
    b.set_xlabel("phi")
    b.set_ylabel("settling velocity [m/s]")
    b.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(IMG / "hindered_settling.png", dpi=120)


def still_water(out):
    case = sphdem.load_case("still-water-bed", ["output.vtk=false", "output.progress=false",
                                                 "geometry.tank_width=0.04",
                                                 "geometry.water_depth=0.04"])
    sphdem.run_case(case, out, overwrite=True)
    with open(out / "series.csv") as f:
        data = list(csv.DictReader(f))[1:]
    s = {k: np.array([float(r[k]) for r in data]) for k in data[0]}
    depth = case.geometry.water_depth
    fig, axes = plt.subplots(1, 3, figsize=(11, 3.0))
    axes[0].plot(s["time"], s["u_max"] / math.sqrt(G * depth))
    axes[0].axhline(0.01, color="r", lw=0.8)
    axes[0].set_ylabel("u_max / sqrt(g H)")
    axes[1].plot(s["time"], s["grain_disp_max"] / case.grains.diameter)
    axes[1].axhline(0.1, color="r", lw=0.8)
    axes[1].set_ylabel("max grain displacement / d50")
    axes[2].plot(s["time"], s["p_bed"] / (1000 * G * depth))
    axes[2].axhspan(0.95, 1.05, color="0.9")
    axes[2].set_ylabel("p_bed / rho g H")
    for ax in axes:
        ax.set_xlabel("t [s]")
    fig.tight_layout()
    fig.savefig(IMG / "still_water_bed.png", dpi=120)
    late = s["time"] >= 0.1
    return {"u_max_over_sqrt_gH_after_0.1s": float(s["u_max"][late].max() / math.sqrt(G * depth)),
            "u_max_over_sqrt_gH_all": float(s["u_max"].max() / math.sqrt(G * depth)),
            "grain_disp_max_over_d50": float(s["grain_disp_max"].max() / case.grains.diameter),
            "p_bed_error_max": float(np.abs(s["p_bed"] / (1000 * G * depth) - 1).max()),
            "fluid_depth_into_bed_over_dx": float(s["fluid_depth_into_bed"].max() / case.sph.dx)}


def main():
    IMG.mkdir(parents=True, exist_ok=True)
    dims = [2] if "--no-3d" in sys.argv else [2, 3]
    results = {dim: {label: settling(dim, label) for label in SETTLING} for dim in dims}
    settling_figure(results)
    table = {f"{dim}D {label}": {"Re": r["re"], "u_t": r["u_t"],
                                  "speed_error": r["mean_speed"] / r["u_t"] - 1,
                                  "slip_error": r["mean_slip"] / r["u_t"] - 1}
             for dim, runs in results.items() for label, r in runs.items()}
    runs = [suspension(phi) for phi in (0.05, 0.15, 0.3)]
    suspension_figure(runs)
    table["hindered"] = [{k: float(v) for k, v in r.items() if not isinstance(v, np.ndarray)}
                         for r in runs]
    table["still_water_bed"] = still_water(Path("/tmp/sphdem-still-water-bed"))
    print(json.dumps(table, indent=2))


if __name__ == "__main__":
    main()
