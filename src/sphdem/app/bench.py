"""`sphdem bench sph`: throughput of a whole fluid step, pairs per second, memory per particle.

Each case is built in-process, warmed up (JIT compile, first neighbour build), then timed over a
fixed number of steps in TIMED_BLOCKS blocks (the rate is the median of the blocks' rates), split
by the phases of step.py (neighbours, fluid rates, integration); the output phase is timed as one
write of the VTK files and a checkpoint. Memory per particle is the solver's arrays plus the peak
of a step's temporaries (a separate, traced pass), over N. Particle-steps count every SPH particle
(fluid and boundary); pairs count the fluid-particle interactions within the support 2h, once per
rate evaluation.
"""
import tempfile
import time
import tracemalloc
from pathlib import Path

import numpy as np

from ..case.schema import apply_overrides, load_case
from ..io.checkpoint import write_checkpoint
from ..io.vtk import PvdSeries
from ..simulation import Simulation
from ..sph.kernels import SUPPORT
from ..state import FLUID

#: the reference case of issue 2 (DualSPHysics' 2D dam-break validation settings)
REFERENCE = ["geometry.column_width=1.0", "geometry.column_height=2.0", "geometry.tank_length=4.0",
             "sph.dx=0.01", "sph.kernel=\"wendland\"", "sph.h_factor=1.414",
             "fluid.sound_speed=88.4", "time.cfl=0.2", "sph.artificial_viscosity=0.02",
             "sph.delta=0.1", "sph.viscous_operator=\"none\""]


def _dam_break_2d(dx):
    return REFERENCE[:3] + [f"sph.dx={dx}"] + REFERENCE[4:]


def _block_3d(dx):
    return ["case.dim=3", "geometry.column_width=0.4", "geometry.tank_depth=0.25",
            "geometry.column_height=1.0", "geometry.tank_length=1.0", f"sph.dx={dx}",
            "sph.kernel=\"wendland\"", "sph.h_factor=1.414", "time.cfl=0.2",
            "sph.artificial_viscosity=0.02", "sph.viscous_operator=\"none\""]


#: the timed steps run in this many blocks; a case's rate is the median of the blocks' rates,
#: which a disturbance of the machine during a few of them does not move (the mean is printed too)
TIMED_BLOCKS = 12
#: (label, case, overrides, steps timed); the 2D dam breaks span 25k to 400k fluid particles.
#: The reference case's 1,200 steps take 14-17 s on the 2-core machine of docs/performance.md:
#: long enough for two runs in one window to agree within a few per cent
CASES = [
    ("dam-break-2d-reference-verlet", "dam-break", REFERENCE + ["time.scheme=\"verlet\""], 1200),
    ("dam-break-2d-reference-symplectic", "dam-break", REFERENCE, 150),
    ("dam-break-2d-25k", "dam-break", _dam_break_2d(0.00894), 150),
    ("dam-break-2d-100k", "dam-break", _dam_break_2d(0.00447), 40),
    ("dam-break-2d-400k", "dam-break", _dam_break_2d(0.002235), 10),
    ("block-3d-25k", "dam-break", _block_3d(0.0159), 40),
    ("block-3d-100k", "dam-break", _block_3d(0.01), 20),
]
#: the sizes of issue 22's GPU goals, run only on the CUDA backend (`--set run.backend=cuda`)
DEVICE_CASES = [("block-3d-1m", "dam-break", _block_3d(0.00464), 20)]
QUICK_SCALE = {"sph.dx=0.00464": "sph.dx=0.05", "sph.dx=0.01": "sph.dx=0.04",
               "sph.dx=0.00894": "sph.dx=0.03", "sph.dx=0.00447": "sph.dx=0.02",
               "sph.dx=0.002235": "sph.dx=0.015", "sph.dx=0.0159": "sph.dx=0.05"}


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


def reachable_arrays(root, depth: int = 3):
    """(path, array) for every NumPy array reachable from `root` through attributes, dicts,
    lists and tuples, `depth` levels down, each object visited once."""
    seen = set()
    level = [("", root)]
    for _ in range(depth + 1):
        following = []
        for path, obj in level:
            if id(obj) in seen:
                continue
            seen.add(id(obj))
            if isinstance(obj, np.ndarray):
                yield path, obj
                continue
            if isinstance(obj, dict):
                items = obj.items()
            elif isinstance(obj, (list, tuple)):
                items = enumerate(obj)
            elif hasattr(obj, "__dict__"):
                items = vars(obj).items()
            else:
                continue
            following += [(f"{path}.{key}", value) for key, value in items]
        level = following


def array_bytes(root, depth: int = 3) -> int:
    """The bytes of every NumPy array reachable from `root` (reachable_arrays), each counted
    once: the solver's persistent state."""
    # views share their base's bytes
    return sum(a.nbytes for _, a in reachable_arrays(root, depth) if a.base is None)


def peak_bytes(root, advance, calls: int = 3) -> int:
    """The persistent arrays reachable from `root` plus the tracemalloc peak of the temporaries
    over a few calls of `advance` (run apart from the timed calls: tracing every allocation
    slows them)."""
    tracemalloc.start()
    for _ in range(calls):
        advance()
    peak = tracemalloc.get_traced_memory()[1]
    tracemalloc.stop()
    return array_bytes(root) + peak


def output_seconds(sim) -> float:
    """The time to write one output of `sim` (its VTK files and a checkpoint), in a scratch
    directory."""
    from ..provenance import code_commit
    from ..runner import write_state_vtk

    with tempfile.TemporaryDirectory() as scratch:
        out = Path(scratch)
        (out / "vtk").mkdir()
        sets = ["fluid", "boundary"] if sim.case.has_fluid else []
        sets += ["grains"] if sim.grains is not None else []
        code_commit()  # asks git once per process (about 10 ms): not a cost of each output
        start = time.perf_counter()
        write_state_vtk(out, sim, "bench", {s: PvdSeries(out / f"{s}.pvd") for s in sets})
        write_checkpoint(out / "bench.h5", sim.state_arrays(), sim.state_scalars(), "")
        return time.perf_counter() - start


def bench_case(label, name, overrides, steps):
    case = load_case(name, overrides + ["output.progress=false"])
    sim = Simulation(case)
    for _ in range(3):  # JIT compile and first neighbour build
        sim.advance()
    sim.state_on_host()  # a GPU backend's neighbour table is on the device
    pairs_per_eval = count_pairs(sim)
    evals = 2 if case.time.scheme == "symplectic" else 1
    sim.timers.seconds.clear()
    n = len(sim.particles)
    block_rates = []
    wall = 0.0
    for block_steps in np.diff(np.linspace(0, steps, min(TIMED_BLOCKS, steps) + 1).astype(int)):
        start = time.perf_counter()
        for _ in range(block_steps):
            sim.advance()
        seconds = time.perf_counter() - start
        wall += seconds
        block_rates.append(n * block_steps / seconds)
    phases = sim.timers.per_step(steps)
    sim.state_on_host()
    phases["output (one)"] = output_seconds(sim)
    bytes_per_particle = peak_bytes(sim, sim.advance) / n
    rate = float(np.median(block_rates))
    pairs = pairs_per_eval * evals * steps
    rates_seconds = phases.get("fluid rates", 0.0) * steps
    print(f"{label}: {rate / 1e6:.3f} M particle-steps/s, {pairs / wall / 1e6:.1f} M pairs/s, "
          f"{bytes_per_particle:.0f} B/particle   "
          f"[median of {len(block_rates)} blocks, {min(block_rates) / 1e6:.3f}-"
          f"{max(block_rates) / 1e6:.3f}; mean {n * steps / wall / 1e6:.3f}; "
          f"N = {n} ({sim.n_fluid} fluid), {steps} steps in {wall:.2f} s, "
          f"{pairs_per_eval / sim.n_fluid:.1f} pairs/fluid particle, {evals} evaluations/step, "
          f"fluid-particle-steps {sim.n_fluid * steps / wall / 1e6:.3f} M/s]", flush=True)
    print(f"  per step: {format_phases(phases)}; fluid rates at "
          f"{pairs / max(rates_seconds, 1e-12) / 1e6:.1f} M pairs/s", flush=True)
    return {"suite": "sph", "label": label, "n": n, "n_fluid": sim.n_fluid, "dim": sim.dim,
            "steps": steps, "wall": wall, "rate": rate, "mean_rate": n * steps / wall,
            "block_rates": block_rates, "pair_rate": pairs / wall,
            "bytes_per_particle": bytes_per_particle, "phases_ms": phases_ms(phases)}


def format_phases(per_step: dict) -> str:
    """'phase 1.23 ms  ...' from seconds per step."""
    return "  ".join(f"{k} {1e3 * v:.2f} ms" for k, v in sorted(per_step.items()))


def phases_ms(per_step: dict) -> dict:
    return {k: round(1e3 * v, 4) for k, v in per_step.items()}


def run_benchmarks(quick: bool = False, only: str | None = None, extra=()) -> list:
    """The fluid suite; `only` picks the cases whose label contains it; `extra`: case keys
    (KEY=VALUE) for every case, e.g. run.backend=cuda, which adds DEVICE_CASES."""
    results = []
    on_device = apply_overrides({}, list(extra)).get("run", {}).get("backend") == "cuda"
    cases = CASES + (DEVICE_CASES if on_device else [])
    for label, name, overrides, steps in cases:
        if only and only not in label:
            continue
        if quick:
            overrides = [QUICK_SCALE.get(o, o) for o in overrides]
            steps = 5
        results.append(bench_case(label, name, overrides + list(extra), steps))
    return results
