"""Time the fluid's rates (step.evaluate_rates: equation of state, wall state, viscosity,
continuity and momentum) on the 25k 2D dam break of `sphdem bench sph`, for the source tree on
PYTHONPATH; run two trees alternately in one window:

    git worktree add /tmp/old REV
    for r in 1 2 3; do for t in /tmp/old/src src; do
        PYTHONPATH=$t python benchmarks/fluid_rates_ab.py $t; done; done

Prints the median and the minimum of 7 blocks of 20 calls [ms per call]."""
import sys
import time

import numpy as np

import sphdem
from sphdem.step import evaluate_rates

try:
    from sphdem.app.bench import _dam_break_2d
except ImportError:  # trees before session 10
    from sphdem.bench import _dam_break_2d

BLOCKS, CALLS = 7, 20


def main(label: str) -> None:
    sim = sphdem.Simulation(sphdem.load_case("dam-break", _dam_break_2d(0.00894)
                                             + ["output.progress=false"]))
    sim.advance()  # compile, first lists
    times = []
    for _ in range(BLOCKS):
        start = time.perf_counter()
        for _ in range(CALLS):
            evaluate_rates(sim, sim.time)
        times.append((time.perf_counter() - start) / CALLS * 1e3)
    print(f"{label} evaluate_rates ms: median {np.median(times):.3f}  min {min(times):.3f}")


if __name__ == "__main__":
    main(sys.argv[1] if len(sys.argv) > 1 else "tree")
