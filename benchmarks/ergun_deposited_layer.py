"""Issue 18, bar 1 on a random packing: the figures of
tests/verification/test_seepage.py::test_flow_through_the_deposited_layer_meets_ergun, printed.
For each of the test's body forces on the water (or those given, m/s^2), the `seepage` case's
deposited layer over 0.01-0.02 s: the middle half's superficial velocity, its particle Reynolds
number, the driving gradient against Ergun's dP/L, and eps against the packing's (about 35 s,
45 s and 6-12 minutes for the test's three), with Ergun over each half of the window too.

    python benchmarks/ergun_deposited_layer.py [BODY_FORCE ...]
"""
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "tests" / "verification"))

from test_averaged_coupling import ergun_pressure_gradient  # noqa: E402
from test_seepage import (ERGUN_BODY_FORCES, core_porosity, fast_seepage,  # noqa: E402
                          layer_porosity_and_diameter)


def main(body_forces):
    for body_force in body_forces:
        start = time.perf_counter()
        sim, rows = fast_seepage(body_force)
        superficial, driving, eps = rows.mean(axis=0)
        fluid = sim.case.fluid
        porosity = core_porosity(sim)
        _, diameter = layer_porosity_and_diameter(sim)
        ergun = ergun_pressure_gradient(porosity, superficial, diameter, fluid.viscosity,
                                        fluid.rest_density)
        reynolds = fluid.rest_density * sim.case.grains.diameter * superficial / fluid.viscosity
        halves = [ergun_pressure_gradient(porosity, u, diameter, fluid.viscosity,
                                          fluid.rest_density) / drive - 1
                  for u, drive, _ in (half.mean(axis=0) for half in np.array_split(rows, 2))]
        print(f"body force {body_force:g} m/s^2: U {1e3 * superficial:.4f} mm/s (Re "
              f"{reynolds:.3f}), driving gradient {driving:.1f} Pa/m, Ergun {ergun:.1f}: "
              f"{100 * (ergun / driving - 1):+.2f}% (halves {100 * halves[0]:+.2f}%, "
              f"{100 * halves[1]:+.2f}%); eps {eps:.4f} against the packing's {porosity:.4f} "
              f"({time.perf_counter() - start:.0f} s)", flush=True)


if __name__ == "__main__":
    main([float(a) for a in sys.argv[1:]] or list(ERGUN_BODY_FORCES.values()))
