"""Time one coupling update (Coupling.update: the fields at the grains, the porosity, the drag
and buoyancy, the reaction on the fluid, alpha_s) on a small still-water bed, for the source
tree on PYTHONPATH; run two trees alternately in one window:

    git worktree add /tmp/old REV
    for r in 1 2 3; do for t in /tmp/old/src src; do
        PYTHONPATH=$t python benchmarks/coupling_update_ab.py $t [small|big]; done; done

Prints the median and the minimum of 7 blocks of 20 calls [ms per call]."""
import sys

import sphdem
from ab_timing import report_calls  # benchmarks/ is the script's folder

#: (tank width, bed height, water depth) [m]: the small bed, and one 7x larger (argv[2] = big)
SIZES = {"small": (0.03, 0.01, 0.03), "big": (0.1, 0.02, 0.05)}
BLOCKS, CALLS = 7, 20


def main(label: str, size: str) -> None:
    width, bed, water = SIZES[size]
    sim = sphdem.Simulation(sphdem.load_case("still-water-bed", [
        f"geometry.tank_width={width}", f"geometry.bed_height={bed}",
        f"geometry.water_depth={water}", "sph.dx=0.0025", "output.progress=false"]))
    for _ in range(5):
        sim.advance()  # compile, first lists
    report_calls(label, "coupling.update", sim.coupling.update, BLOCKS, CALLS,
                 extra=f"  ({len(sim.grains.grains)} grains, {sim.n_fluid} fluid particles)")


if __name__ == "__main__":
    args = sys.argv[1:] + ["tree", "small"][len(sys.argv) - 1:]
    main(args[0], args[1])
