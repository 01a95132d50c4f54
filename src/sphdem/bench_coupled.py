"""`sphdem bench coupled`: the cost of a coupled step split by phase, for the still-water bed at
the paper's resolution (SPH spacing 5 mm, d50 = 0.85 mm +/- 20%, 0.15 m of water), on a bed
shorter than the paper's 0.45 m so that it deposits in well under a minute (docs/performance.md).

Phases are those of step.py: neighbours (fluid list, bed boundary, grain->fluid list), fluid
(rates, integration), coupling (fields, porosity, forces, reaction, alpha_s) and grains (the
sub-steps). The issue's bar: the coupling costs no more than the fluid step it belongs to.
"""
import time
import tracemalloc

from .case.schema import load_case
from .simulation import Simulation

PAPER = ["geometry.tank_width=0.12", "geometry.bed_height=0.085", "geometry.water_depth=0.15",
         "sph.dx=0.005", "grains.diameter=0.85e-3", "grains.diameter_spread=0.2"]
QUICK = ["geometry.tank_width=0.03", "geometry.bed_height=0.01", "geometry.water_depth=0.03",
         "sph.dx=0.0025"]


def run_coupled_benchmark(quick: bool = False, steps: int = 200) -> int:
    case = load_case("still-water-bed", (QUICK if quick else PAPER) + ["output.progress=false"])
    built = time.perf_counter()
    sim = Simulation(case)
    build_seconds = time.perf_counter() - built
    for _ in range(3):  # JIT compile and the first lists
        sim.advance()
    steps = 5 if quick else steps
    sim.timers.seconds.clear()
    start = time.perf_counter()
    substeps = 0
    for _ in range(steps):
        sim.advance()
        substeps += sim.coupling.substeps
    wall = time.perf_counter() - start
    phases = dict(sim.timers.seconds)
    # memory in a separate pass: tracing every allocation would slow the timed steps
    tracemalloc.start()
    for _ in range(3):
        sim.advance()
    peak = tracemalloc.get_traced_memory()[1]
    tracemalloc.stop()
    n_grains = len(sim.grains.grains)
    n_sph = len(sim.particles)
    split = "  ".join(f"{k} {1e3 * v / steps:.2f} ms" for k, v in sorted(phases.items()))
    print(f"still-water-bed-paper: {1e3 * wall / steps:.2f} ms per fluid step  [{split}]")
    print(f"  N = {sim.n_fluid} fluid, {n_sph - sim.n_fluid} boundary, {n_grains} grains; "
          f"{substeps / steps:.1f} grain sub-steps per fluid step; "
          f"{n_grains * substeps / wall / 1e6:.2f} M grain-steps/s; "
          f"{n_sph * steps / wall / 1e6:.3f} M SPH particle-steps/s; "
          f"exposed grains {int(sim.coupling.exposed.sum())}; "
          f"peak memory of a step {peak / (n_sph + n_grains):.0f} B/particle (beyond the "
          f"particle arrays); bed built or loaded in "
          f"{build_seconds:.1f} s")
    coupling, fluid = phases.get("coupling", 0.0), phases.get("fluid", 0.0)
    print(f"  coupling / fluid = {coupling / max(fluid, 1e-12):.2f} (the bar: <= 1)", flush=True)
    return 0
