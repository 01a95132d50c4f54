"""The averaged coupling's packed-bed figures of docs/validation.md: the superficial velocity's
approach to steady flow against the Ergun (1952) velocity for the same body force, and the
porosities. Runs tests/verification/test_averaged_coupling.py's packed bed (about 15 s).

    python benchmarks/averaged_figures.py
"""
import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "tests" / "verification"))

from sphdem.app.plotting import plt, save_figure  # noqa: E402
from sphdem.state import FLUID  # noqa: E402
from test_averaged_coupling import (DIAMETER, VISCOSITY, WATER, ergun_pressure_gradient,  # noqa: E402
                                    packed_bed, packing_porosity)

BODY_FORCE = 0.5  # the packed bed's g_x [m/s^2]


def ergun_velocity(porosity, gradient):
    """The U at which Ergun's dP/L equals `gradient` (bisection)."""
    lo, hi = 0.0, 1.0
    for _ in range(200):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if ergun_pressure_gradient(porosity, mid) < gradient else (lo, mid)
    return 0.5 * (lo + hi)


def main():
    sim, flux = packed_bed.__wrapped__()
    eps = packing_porosity(sim)
    p = sim.particles
    late = flux[flux[:, 0] > 0.008, 1].mean()
    u_ergun = ergun_velocity(eps, WATER * BODY_FORCE)
    print(f"packing eps {eps:.4f}; water's mean eps {p.porosity[p.kind == FLUID].mean():.4f}; "
          f"grains' mean eps {sim.coupling.porosity.mean():.4f}")
    print(f"steady U {late:.4e} m/s (Re {WATER * DIAMETER * late / VISCOSITY:.3f}); Ergun U "
          f"{u_ergun:.4e} m/s; Ergun dP/L at U {ergun_pressure_gradient(eps, late):.1f} Pa/m "
          f"against rho0 g_x = {WATER * BODY_FORCE:.1f} Pa/m")
    fig, ax = plt.subplots(figsize=(6, 4))
    ax.plot(flux[:, 0] * 1e3, flux[:, 1] * 1e3, label="sphdem, averaged coupling")
    ax.axhline(u_ergun * 1e3, color="k", ls="--", label=f"Ergun (1952), eps = {eps:.3f}")
    ax.set_xlabel("t [ms]")
    ax.set_ylabel("superficial velocity U [mm/s]")
    ax.set_title("water through fixed grains (phi = 0.4), g_x = 0.5 m/s^2")
    ax.legend()
    print("wrote", save_figure(fig, ROOT / "docs" / "img" / "averaged_packed_bed.png"))


if __name__ == "__main__":
    main()
