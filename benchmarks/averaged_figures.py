"""The averaged coupling's packed-bed figures of docs/validation.md: for each particle Reynolds
number of tests/verification/test_averaged_coupling.py's packed bed (0.1, 1, 10), the
superficial velocity's approach to steady flow over the Ergun (1952) velocity for the same body
force, and the porosities. Runs the test's three beds (about 30 s).

    python benchmarks/averaged_figures.py
"""
import sys
from pathlib import Path
from types import SimpleNamespace

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "tests" / "verification"))

from sphdem.app.plotting import plt, save_figure  # noqa: E402
from sphdem.state import FLUID  # noqa: E402
from test_averaged_coupling import (BED_REYNOLDS, DIAMETER, VISCOSITY, WATER,  # noqa: E402
                                    ergun_pressure_gradient, packed_bed, packing_porosity)


def ergun_velocity(porosity, gradient):
    """The U at which Ergun's dP/L equals `gradient` (bisection)."""
    lo, hi = 0.0, 1.0
    for _ in range(200):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if ergun_pressure_gradient(porosity, mid) < gradient else (lo, mid)
    return 0.5 * (lo + hi)


def main():
    fig, ax = plt.subplots(figsize=(6, 4))
    for reynolds in BED_REYNOLDS:
        sim, flux, _ = packed_bed.__wrapped__(SimpleNamespace(param=reynolds))
        eps = packing_porosity(sim)
        p = sim.particles
        gx = sim.case.gravity.x
        late = flux[flux[:, 0] > 0.008, 1].mean()
        u_ergun = ergun_velocity(eps, WATER * gx)
        eps_bar = sim.coupling.per_grain("eps_bar")[sim.coupling.active].mean()
        print(f"Re {reynolds:g}: g_x {gx:.4g} m/s^2; packing eps {eps:.4f}, water's mean eps "
              f"{p.porosity[p.kind == FLUID].mean():.4f}, at the grains {eps_bar:.4f}; steady U "
              f"{late:.4e} m/s (Re {WATER * DIAMETER * late / VISCOSITY:.3f}), Ergun U "
              f"{u_ergun:.4e} m/s; Ergun dP/L at U against rho0 g_x "
              f"{100 * (ergun_pressure_gradient(eps, late) / (WATER * gx) - 1):+.2f}%")
        ax.plot(flux[:, 0] * 1e3, flux[:, 1] / u_ergun, label=f"Re {reynolds:g}")
    ax.axhline(1.0, color="k", ls="--", label="Ergun (1952)")
    ax.set_xlabel("t [ms]")
    ax.set_ylabel("superficial velocity U / Ergun's U")
    ax.set_ylim(0.8, 1.1)
    ax.set_title("water through fixed grains (eps = 0.6), averaged coupling")
    ax.legend()
    print("wrote", save_figure(fig, ROOT / "docs" / "img" / "averaged_packed_bed.png"))


if __name__ == "__main__":
    main()
