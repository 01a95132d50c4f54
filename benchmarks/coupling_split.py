"""The coupled step's split by coupling kernel, from a run's checkpoint (docs/performance.md):

    python benchmarks/coupling_split.py RUN/checkpoints/checkpoint_N.h5 [STEPS] [KEY=VALUE ...]

(KEY=VALUE: overrides such as coupling.porosity_sum='"lattice"', as a restart would take them.)

Every coupling loop of the backend (the coupler calls them as backend.NAME), bed helper and
Coupling method listed below is wrapped in a timer (cell_sort: every caller's, the fluid's list
rebuild too); the fluid step's phases and the grain sub-steps' phases come from the
simulation's own timers. A/B: run it on two checkouts in the same window."""
import collections
import sys
import time

import sphdem.backends.cpu as backend
import sphdem.coupling.coupler as coupler
from sphdem.app.bench_coupled import coupled_simulation

DRIVERS = ["fluid_velocity_laplacian", "grain_fluid_fields", "grain_solid_sums",
           "lattice_grain_sums",
           "grain_fluid_forces", "spread_reaction", "grain_volume_near_fluid",
           "suspended_fraction_field", "grains_near_fluid", "cell_sort"]
BED_HELPERS = ["bed_surface", "bed_boundary_points", "clear_of_fluid"]
METHODS = ["rebuild", "regenerate_bed", "update_mobilised", "returns_to_fluid"]
#: fluid steps taken before the timing starts (compilation, the first lists)
WARM_UP_STEPS = 5

spent = collections.Counter()
calls = collections.Counter()


def timed(function, label):
    """`function` with its time and calls added to spent[label], calls[label]."""
    def wrapper(*args, **kwargs):
        start = time.perf_counter()
        result = function(*args, **kwargs)
        spent[label] += time.perf_counter() - start
        calls[label] += 1
        return result
    return wrapper


if __name__ == "__main__":
    for name in DRIVERS:
        setattr(backend, name, timed(getattr(backend, name), name))
    for name in BED_HELPERS:
        setattr(coupler, name, timed(getattr(coupler, name), name))
    for name in METHODS:
        setattr(coupler.Coupling, name, timed(getattr(coupler.Coupling, name), "M." + name))
    sim = coupled_simulation("wall-jet", sys.argv[3:], sys.argv[1])
    for _ in range(WARM_UP_STEPS):
        sim.advance()
    spent.clear()
    calls.clear()
    sim.timers.seconds.clear()
    sim.grains.timers.seconds.clear()
    steps = int(sys.argv[2]) if len(sys.argv) > 2 else 100
    start = time.perf_counter()
    for _ in range(steps):
        sim.advance()
    wall = time.perf_counter() - start
    print(f"{wall / steps * 1e3:.1f} ms/step; phases",
          {k: round(v * 1e3, 2) for k, v in sim.timers.per_step(steps).items()})
    for label, seconds in spent.most_common():
        print(f"{label:28s} {seconds / steps * 1e3:7.2f} ms/step  "
              f"calls/step {calls[label] / steps:.2f}")
    print("grain phases", {k: round(v * 1e3, 2) for k, v in sim.grains.timers.per_step(steps).items()})
    print("active grains", len(sim.coupling.active), "porosity updates",
          sim.coupling.porosity_updates)
