"""Issue 18, bar 2 against the resolution: the `seepage` permeameter's decay rate at several
water spacings, each against Darcy with the layer's Ergun permeability (the reference of
tests/verification/test_seepage.py, which runs the case's own dx), printed and drawn into
docs/img/seepage_convergence.png. The layer (3,076 grains) is the same bed at every spacing,
deposited once and cached; the four runs take about 4 minutes after that.

    python benchmarks/seepage_convergence.py [DX_MM ...]
"""
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "tests" / "verification"))

from sphdem.app.plotting import plt, save_figure  # noqa: E402
from test_seepage import drain, expected_decay_rate  # noqa: E402

SPACINGS_MM = (0.625, 0.5, 0.4, 1.0 / 3.0)  # 16, 20, 25, 30 to the 10 mm periodic width


def main(spacings_mm):
    rows = []
    for dx_mm in spacings_mm:
        sim, rates = drain([f"sph.dx={dx_mm * 1e-3:.9g}"])
        measured, expected = rates[:, 1].mean(), expected_decay_rate(sim)
        h = sim.case.smoothing_length
        layer = sim.case.geometry.bed_height
        excess = measured / expected - 1.0
        rows.append((h / layer, excess))
        print(f"dx {dx_mm:g} mm: h {1e3 * h:.3f} mm = {h / sim.case.grains.diameter:.2f} d50, "
              f"L / h {layer / h:.1f}; decay rate {measured:.5f} 1/s (steps "
              f"{rates[:, 1].min():.5f}-{rates[:, 1].max():.5f}) against Darcy-Ergun "
              f"{expected:.5f}: {100 * excess:+.1f}%; wall-guard corrections "
              f"{sim.fluid_wall_corrections}, drained {sim.drained_count}", flush=True)
    fig, ax = plt.subplots(figsize=(5.5, 3.8))
    ax.plot([r[0] for r in rows], [100 * r[1] for r in rows], "o-", label="sphdem, averaged")
    ax.axhspan(-10, 10, color="0.9", label="bar: 10%")
    ax.axhline(0.0, color="k", lw=0.8)
    ax.set_xlim(left=0.0)
    ax.set_xlabel("h / L (smoothing length over the layer's thickness)")
    ax.set_ylabel("decay rate against Darcy-Ergun [%]")
    ax.set_title("Seepage through a 12 mm layer of 0.2 mm sand")
    ax.legend()
    print(save_figure(fig, ROOT / "docs" / "img" / "seepage_convergence.png"))


if __name__ == "__main__":
    main([float(a) for a in sys.argv[1:]] or SPACINGS_MM)
