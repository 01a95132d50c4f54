"""Time GrainSystem.compute_forces (contacts, bonds, walls) on the 2D 50k bed of
`sphdem bench dem`, for the source tree on PYTHONPATH; run two trees alternately in one window:

    git worktree add /tmp/old REV
    for r in 1 2 3; do for t in /tmp/old/src src; do
        PYTHONPATH=$t python benchmarks/grain_forces_ab.py $t; done; done

Prints the median and the minimum of 7 blocks of 100 calls [ms per call]."""
import sys

try:
    from sphdem.app.bench_dem import tiled_bed
except ImportError:  # trees before session 10
    from sphdem.bench_dem import tiled_bed
from sphdem.case.grain_builders import grain_system
from sphdem.state import Grains
from ab_timing import report_calls  # benchmarks/ is the script's folder

BLOCKS, CALLS = 7, 100


def main(label: str) -> None:
    case, state, walls, lo, hi, periodic = tiled_bed(2, 25, 1)
    system = grain_system(case, Grains.from_persistent(state), walls, lo, hi, periodic=periodic)
    system.restore(state, {})
    system.run(20)  # compile, first list
    report_calls(label, "compute_forces", system.compute_forces, BLOCKS, CALLS)


if __name__ == "__main__":
    main(sys.argv[1] if len(sys.argv) > 1 else "tree")
