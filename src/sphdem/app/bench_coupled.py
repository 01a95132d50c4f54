"""`sphdem bench coupled`: the cost of a coupled fluid step split by phase, for
- the still-water bed at the paper's resolution (SPH spacing 5 mm, d50 = 0.85 mm +/- 20%, 0.15 m
  of water), on a bed shorter than the paper's 0.45 m so that it deposits in minutes;
- the wall jet at its `paper` preset (the 0.45 m bed, cached after its first deposition), from
  t = 0 or, with --checkpoint, from a checkpoint of a wall-jet run (the eroding bed).

Phases are those of step.py: neighbours (fluid list, bed boundary, grain->fluid list), fluid rates,
integration, coupling (fields, porosity, forces, reaction, alpha_s) and grains (the sub-steps),
the grains split again into list, contacts, walls and integration (dem/system.py). The bar of
issue 4: the coupling costs no more than the fluid step it belongs to.
"""
import time
from pathlib import Path

from .bench import format_phases, peak_bytes, phases_ms
from ..case.schema import load_case
from ..io.checkpoint import read_checkpoint
from ..simulation import Simulation

STILL_WATER_PAPER = ["geometry.tank_width=0.12", "geometry.bed_height=0.085",
                     "geometry.water_depth=0.15", "sph.dx=0.005", "grains.diameter=0.85e-3",
                     "grains.diameter_spread=0.2"]
#: (label, case, overrides, fluid steps timed, overrides for --quick)
CASES = [
    ("still-water-bed-paper", "still-water-bed", STILL_WATER_PAPER, 200,
     ["geometry.tank_width=0.03", "geometry.bed_height=0.01", "geometry.water_depth=0.03",
      "sph.dx=0.0025"]),
    ("wall-jet-paper", "wall-jet", ["case.preset=\"paper\""], 150, ["case.preset=\"coarse\""]),
]
#: simulated time over which the wall jet's cost is projected (its `paper` preset's end)
WALL_JET_END = 3.0


def coupled_simulation(name, overrides, checkpoint=None) -> Simulation:
    """The case, or the state saved in `checkpoint` (a run's HDF5 checkpoint), with
    `overrides` applied (on a checkpoint, only those a restart accepts make sense)."""
    if checkpoint is None:
        return Simulation(load_case(name, overrides + ["output.progress=false"]))
    from ..runner import checkpoint_case

    arrays, scalars, case_text = read_checkpoint(Path(checkpoint))
    sim = Simulation(checkpoint_case(case_text, scalars,
                                         list(overrides) + ["output.progress=false"]))
    sim.restore(arrays, scalars)
    return sim


def bench_case(label, name, overrides, steps, checkpoint=None) -> dict:
    built = time.perf_counter()
    sim = coupled_simulation(name, overrides, checkpoint)
    build_seconds = time.perf_counter() - built
    for _ in range(3):  # JIT compile and the first lists
        sim.advance()
    sim.timers.seconds.clear()
    sim.grains.timers.seconds.clear()
    start_time = sim.time
    start = time.perf_counter()
    substeps = 0
    for _ in range(steps):
        sim.advance()
        substeps += sim.coupling.substeps
    sim.state_on_host()  # a GPU's kernels are done, and the state on the host (CPU: no-op)
    wall = time.perf_counter() - start
    phases = sim.timers.per_step(steps)
    grain_phases = sim.grains.timers.per_step(steps)
    n_grains = len(sim.grains.grains)
    n_sph = len(sim.particles)
    bytes_per_particle = peak_bytes(sim, sim.advance) / (n_sph + n_grains)
    sim.state_on_host()  # after that step too, for the counts below
    dt = (sim.time - start_time) / steps
    print(f"{label}: {1e3 * wall / steps:.2f} ms per fluid step  [{format_phases(phases)}]")
    print(f"  grains per fluid step: {format_phases(grain_phases)}")
    print(f"  N = {sim.n_fluid} fluid, {n_sph - sim.n_fluid} boundary, {n_grains} grains; "
          f"t = {start_time:.3f} s, dt = {dt:.3g} s; "
          f"{substeps / steps:.1f} grain sub-steps per fluid step; "
          f"{n_grains * substeps / wall / 1e6:.2f} M grain-steps/s; "
          f"{n_sph * steps / wall / 1e6:.3f} M SPH particle-steps/s; "
          f"exposed grains {int(sim.coupling.exposed.sum())}; "
          f"memory {bytes_per_particle:.0f} B/particle (arrays and a step's peak); built or "
          f"loaded in {build_seconds:.1f} s")
    fluid = phases.get("fluid rates", 0.0) + phases.get("integration", 0.0)
    coupling = phases.get("coupling", 0.0)
    print(f"  coupling / fluid = {coupling / max(fluid, 1e-12):.2f} (the bar: <= 1)", flush=True)
    result = {"suite": "coupled", "label": label, "n": n_sph + n_grains, "n_fluid": sim.n_fluid,
              "n_grains": n_grains, "steps": steps, "wall": wall, "dt": dt,
              "substeps": substeps / steps, "ms_per_step": 1e3 * wall / steps,
              "bytes_per_particle": bytes_per_particle, "phases_ms": phases_ms(phases),
              "grain_phases_ms": phases_ms(grain_phases)}
    if name == "wall-jet":
        projected = WALL_JET_END / dt * wall / steps
        result["projected_wall_seconds"] = projected
        print(f"  3 s of simulated time at this cost: {projected / 60:.0f} min (the target of "
              f"issue 6: 10 min)", flush=True)
    return result


def run_coupled_benchmarks(quick: bool = False, only: str | None = None,
                           checkpoint: str | None = None) -> list:
    results = []
    for label, name, overrides, steps, quick_overrides in CASES:
        if only and only not in label:
            continue
        if checkpoint is not None and name != "wall-jet":
            continue
        if quick:
            overrides, steps = quick_overrides, 5
        results.append(bench_case(label, name, overrides, steps, checkpoint))
    return results
