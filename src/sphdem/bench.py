"""`sphdem bench sph`: throughput of a whole fluid step, pairs per second, memory per particle.

Each case is built in-process, warmed up (JIT compile, first neighbour build), then timed over a
fixed number of steps. Particle-steps count every SPH particle (fluid and boundary); pairs count
the fluid-particle interactions within the support 2h, once per rate evaluation.
"""
import time
import tracemalloc

import numpy as np

from .case.schema import load_case
from .simulation import Simulation
from .sph.kernels import SUPPORT
from .state import FLUID

#: the reference case of issue 2 (DualSPHysics' 2D dam-break validation settings)
REFERENCE = ["geometry.column_width=1.0", "geometry.column_height=2.0", "geometry.tank_length=4.0",
             "sph.dx=0.01", "sph.kernel=\"wendland\"", "sph.h_factor=1.414",
             "fluid.sound_speed=88.4", "time.cfl=0.2", "sph.artificial_viscosity=0.02",
             "sph.delta=0.1", "sph.viscous_operator=\"none\""]


def _dam_break_2d(dx):
    return REFERENCE[:3] + [f"sph.dx={dx}"] + REFERENCE[4:]


SUITES = {
    "sph": [
        ("dam-break-2d-reference-verlet", "dam-break", REFERENCE + ["time.scheme=\"verlet\""], 300),
        ("dam-break-2d-reference-symplectic", "dam-break", REFERENCE, 150),
        ("dam-break-2d-25k", "dam-break", _dam_break_2d(0.00894), 150),
        ("dam-break-2d-100k", "dam-break", _dam_break_2d(0.00447), 40),
        ("block-3d-100k", "dam-break", ["case.dim=3", "geometry.column_width=0.4",
                                        "geometry.tank_depth=0.25", "geometry.column_height=1.0",
                                        "geometry.tank_length=1.0", "sph.dx=0.01",
                                        "sph.kernel=\"wendland\"", "sph.h_factor=1.414",
                                        "time.cfl=0.2", "sph.artificial_viscosity=0.02",
                                        "sph.viscous_operator=\"none\""], 20),
    ],
}
QUICK_SCALE = {"sph.dx=0.01": "sph.dx=0.04", "sph.dx=0.00894": "sph.dx=0.03",
               "sph.dx=0.00447": "sph.dx=0.02"}


def count_pairs(sim) -> int:
    """Fluid-particle interactions within the support, from the Verlet table."""
    p = sim.particles
    fluid = np.flatnonzero(p.kind == FLUID)
    radius2 = (SUPPORT * sim.h) ** 2
    total = 0
    for chunk in np.array_split(fluid, max(1, len(fluid) // 20000)):
        nb = sim.nbr.table[chunk]
        valid = np.arange(nb.shape[1])[None, :] < sim.nbr.counts[chunk][:, None]
        d = p.pos[chunk][:, None, :] - p.pos[nb]
        for axis in range(3):
            if sim.box[axis] > 0:
                d[..., axis] -= sim.box[axis] * np.round(d[..., axis] / sim.box[axis])
        total += int(((np.einsum("ijk,ijk->ij", d, d) < radius2) & valid).sum())
    return total


def bench_case(label, name, overrides, steps):
    case = load_case(name, overrides + ["output.progress=false"])
    tracemalloc.start()
    sim = Simulation(case)
    for _ in range(3):  # JIT compile and first neighbour build
        sim.advance()
    pairs_per_eval = count_pairs(sim)  # before the memory window: its temporaries are not the solver's
    tracemalloc.reset_peak()
    base = tracemalloc.get_traced_memory()[0]
    evals = 2 if case.time.scheme == "symplectic" else 1
    start = time.perf_counter()
    for _ in range(steps):
        sim.advance()
    wall = time.perf_counter() - start
    peak = tracemalloc.get_traced_memory()[1]
    tracemalloc.stop()
    n = len(sim.particles)
    rate = n * steps / wall
    pair_rate = pairs_per_eval * evals * steps / wall
    bytes_per_particle = max(peak, base) / n
    print(f"{label}: {rate / 1e6:.3f} M particle-steps/s, {pair_rate / 1e6:.1f} M pairs/s, "
          f"{bytes_per_particle:.0f} B/particle   "
          f"[N = {n} ({sim.n_fluid} fluid), {steps} steps in {wall:.2f} s, "
          f"{pairs_per_eval / sim.n_fluid:.1f} pairs/fluid particle, {evals} evaluations/step, "
          f"fluid-particle-steps {sim.n_fluid * steps / wall / 1e6:.3f} M/s]", flush=True)
    return {"label": label, "n": n, "rate": rate, "pair_rate": pair_rate,
            "bytes_per_particle": bytes_per_particle}


def run_benchmarks(suite: str = "sph", quick: bool = False) -> int:
    for label, name, overrides, steps in SUITES[suite]:
        if quick:
            overrides = [QUICK_SCALE.get(o, o) for o in overrides]
            steps = 5
        bench_case(label, name, overrides, steps)
    return 0
