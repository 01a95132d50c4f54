"""Where a coupled step's temporary memory goes (docs/performance.md, issue 6's memory target):
the tracemalloc peak above the memory held on entry, for each of the step's calls, in bytes per
particle (grains + SPH particles), the largest over a few fluid steps from a checkpoint. The
benchmarks' "peak" is the persistent arrays plus the largest of these.

    python benchmarks/memory_peak.py RUN/checkpoints/checkpoint_N.h5 [STEPS]
"""
import sys
import tracemalloc
from collections import defaultdict

from sphdem import step as step_module
from sphdem.app.bench_coupled import coupled_simulation

peaks = defaultdict(int)
stack = []  # [name, held on entry, largest peak seen in the nested calls]


def traced(name, function):
    def wrapper(*args, **kwargs):
        if stack:  # the caller's peak so far, before it is reset for this call
            stack[-1][2] = max(stack[-1][2], tracemalloc.get_traced_memory()[1])
        stack.append([name, tracemalloc.get_traced_memory()[0], 0])
        tracemalloc.reset_peak()
        try:
            return function(*args, **kwargs)
        finally:
            _, held, nested = stack.pop()
            peak = max(nested, tracemalloc.get_traced_memory()[1])
            peaks[name] = max(peaks[name], peak - held)
            if stack:
                stack[-1][2] = max(stack[-1][2], peak)
    return wrapper


def instrument(sim):
    for name in ("rebuild_neighbours", "guard_walls", "remove_outflow", "check_grains",
                 "advance"):
        setattr(sim, name, traced(name, getattr(sim, name)))
    for name in ("update", "rebuild", "plan_substeps"):
        setattr(sim.coupling, name, traced(f"coupling.{name}", getattr(sim.coupling, name)))
    for name in ("run", "rebuild", "mark_wall_candidates"):
        setattr(sim.grains, name, traced(f"grains.{name}", getattr(sim.grains, name)))
    step_module.evaluate_rates = traced("evaluate_rates", step_module.evaluate_rates)
    step_module.fluid_extrema = traced("fluid_extrema", step_module.fluid_extrema)


if __name__ == "__main__":
    steps = int(sys.argv[2]) if len(sys.argv) > 2 else 20
    sim = coupled_simulation("wall-jet", [], sys.argv[1])
    for _ in range(3):  # JIT compile and the first lists
        sim.advance()
    n = len(sim.particles) + len(sim.grains.grains)
    instrument(sim)
    sim.grains.rebuild()  # one list build is always among the steps measured
    tracemalloc.start()
    for _ in range(steps):
        sim.advance()
    tracemalloc.stop()
    for name, size in sorted(peaks.items(), key=lambda item: -item[1]):
        print(f"{size / n:8.1f} B  {name}")
    print(f"({n} particles, {steps} fluid steps)")
