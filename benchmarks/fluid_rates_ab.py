"""Time the fluid's rates (step.evaluate_rates: equation of state, wall state, viscosity,
continuity and momentum) on the 25k 2D dam break of `sphdem bench sph`, for the source tree on
PYTHONPATH; run two trees alternately in one window:

    git worktree add /tmp/old REV
    for r in 1 2 3; do for t in /tmp/old/src src; do
        PYTHONPATH=$t python benchmarks/fluid_rates_ab.py $t; done; done

Prints the median and the minimum of 7 blocks of 20 calls [ms per call]."""
import sys

import sphdem
from sphdem.step import evaluate_rates

try:
    from sphdem.app.bench import _dam_break_2d
except ImportError:  # trees before session 10
    from sphdem.bench import _dam_break_2d
from ab_timing import report_calls  # benchmarks/ is the script's folder

BLOCKS, CALLS = 7, 20


def main(label: str) -> None:
    sim = sphdem.Simulation(sphdem.load_case("dam-break", _dam_break_2d(0.00894)
                                             + ["output.progress=false"]))
    sim.advance()  # compile, first lists
    report_calls(label, "evaluate_rates", lambda: evaluate_rates(sim, sim.time), BLOCKS, CALLS)


if __name__ == "__main__":
    main(sys.argv[1] if len(sys.argv) > 1 else "tree")
