"""The coupled step's split by coupling kernel, from a run's checkpoint (docs/performance.md):

    python benchmarks/coupling_split.py RUN/checkpoints/checkpoint_N.h5 [STEPS]

Every coupling driver and Coupling method is wrapped in a timer; the fluid step's phases come
from the simulation's own timers. A/B: run it on two checkouts in the same window."""
import sys, time, collections
import numpy as np
import sphdem.coupling.coupler as cp
from sphdem.bench_coupled import coupled_simulation
spent = collections.Counter(); calls = collections.Counter()
def wrap(mod, name):
    f = getattr(mod, name)
    def timed(*a, **k):
        t = time.perf_counter(); r = f(*a, **k); spent[name] += time.perf_counter() - t; calls[name] += 1; return r
    setattr(mod, name, timed)
for n in ["fluid_velocity_laplacian", "grain_fluid_fields", "grain_solid_sums", "grain_fluid_forces",
          "spread_reaction", "grain_volume_near_fluid", "suspended_fraction_field", "grains_near_fluid",
          "cell_sort", "bed_surface", "bed_boundary_points", "clear_of_fluid"]:
    wrap(cp, n)
for meth in ["rebuild", "regenerate_bed", "update_mobilised", "returns_to_fluid"]:
    f = getattr(cp.Coupling, meth)
    def make(f, meth):
        def timed(self, *a, **k):
            t = time.perf_counter(); r = f(self, *a, **k); spent["M." + meth] += time.perf_counter() - t; calls["M." + meth] += 1; return r
        return timed
    setattr(cp.Coupling, meth, make(f, meth))
sim = coupled_simulation("wall-jet", [], sys.argv[1])
for _ in range(5):
    sim.advance()
spent.clear(); calls.clear(); sim.timers.seconds.clear(); sim.grains.timers.seconds.clear()
steps = int(sys.argv[2]) if len(sys.argv) > 2 else 100
t = time.perf_counter()
for _ in range(steps):
    sim.advance()
wall = time.perf_counter() - t
print(f"{wall / steps * 1e3:.1f} ms/step; phases", {k: round(v / steps * 1e3, 2) for k, v in sim.timers.seconds.items()})
for k, v in spent.most_common():
    print(f"{k:28s} {v / steps * 1e3:7.2f} ms/step  calls/step {calls[k] / steps:.2f}")
print("grain phases", {k: round(v * 1e3, 2) for k, v in sim.grains.timers.per_step(steps).items()})
print("active grains", len(sim.coupling.active), "porosity updates", sim.coupling.porosity_updates)
