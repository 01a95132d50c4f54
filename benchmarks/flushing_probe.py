"""The reservoir flushing's water and sand far from the gate over the first instants
(docs/model.md, the bed as the fluid sees it): the water's median pressure over its hydrostatic
one, its mean vertical speed and lowest point, and the grains' largest upward speed and the
count standing above the layer, at x < XMAX.

    python benchmarks/flushing_probe.py [--end 0.15] [--xmax 0.3] [--freeze-grains]
        [--set key=value ...]     (default: the coarse preset)
"""
import argparse

import numpy as np

import sphdem
from sphdem.simulation import Simulation
from sphdem.state import FLUID

#: rows printed per simulated second
ROWS_PER_SECOND = 250
#: only the water deeper than this share of the column is compared with hydrostatics
DEEP_SHARE = 0.3

if __name__ == "__main__":
    parser = argparse.ArgumentParser()
    parser.add_argument("--end", type=float, default=0.15)
    parser.add_argument("--xmax", type=float, default=0.3)
    parser.add_argument("--freeze-grains", action="store_true")
    parser.add_argument("--set", action="append", default=[])
    args = parser.parse_args()
    case = sphdem.load_case("reservoir-flushing", ["case.preset=coarse",
                                                   "output.progress=false"] + args.set)
    sim = Simulation(case)
    if args.freeze_grains:
        sim.grains.run = lambda substeps: None
    rho_g = case.fluid.rest_density * abs(case.gravity.z)
    layer_top = case.geometry.sediment_height
    water_top = layer_top + case.geometry.water_depth
    due = 0.0
    print("t [s] | p/p_hyd median (5-95%) | water mean vz [m/s] | water min z [m] "
          "| grain max vz [m/s] | grains above the layer")
    while sim.time <= args.end:
        if sim.time >= due and sim.step > 0:
            p = sim.particles
            water = (p.kind == FLUID) & (p.pos[:, 0] < args.xmax)
            hydrostatic = rho_g * (water_top - p.pos[water, 2])
            deep = hydrostatic > DEEP_SHARE * rho_g * case.geometry.water_depth
            ratio = p.pressure[water][deep] / hydrostatic[deep]
            g = sim.grains.grains
            far = g.pos[:, 0] < args.xmax
            above = int((g.pos[far, 2] + g.radius[far] > layer_top + 0.5 * g.radius.max()).sum())
            print(f"{sim.time:.4f} | {np.median(ratio):+.3f} ({np.percentile(ratio, 5):+.2f}, "
                  f"{np.percentile(ratio, 95):+.2f}) | {p.vel[water, 2].mean():+.4f} | "
                  f"{p.pos[water, 2].min():.4f} | {g.vel[far, 2].max():+.4f} | {above}",
                  flush=True)
            due += 1.0 / ROWS_PER_SECOND
        sim.advance()
