"""Where a coupled run's memory goes (docs/performance.md, issue 6's memory target): the NumPy
arrays reachable from the simulation (`bench.reachable_arrays`, as the benchmarks count them),
largest first, in bytes per particle (grains + SPH particles), after a few fluid steps from a
wall-jet checkpoint.

    python benchmarks/memory_split.py RUN/checkpoints/checkpoint_N.h5
"""
import sys

from sphdem.app.bench import reachable_arrays
from sphdem.app.bench_coupled import coupled_simulation

if __name__ == "__main__":
    sim = coupled_simulation("wall-jet", [], sys.argv[1])
    for _ in range(3):
        sim.advance()
    n = len(sim.particles) + len(sim.grains.grains)
    rows = sorted(((a.nbytes / n, path, a.shape, a.dtype)
                   for path, a in reachable_arrays(sim, depth=4) if a.base is None),
                  key=lambda row: -row[0])
    for size, path, shape, dtype in rows[:30]:
        print(f"{size:7.1f} B  sim{path} {shape} {dtype}")
    print(f"all arrays: {sum(row[0] for row in rows):.0f} B per particle ({n} particles)")
