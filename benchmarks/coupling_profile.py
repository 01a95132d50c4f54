"""Where a coupled step's coupling time goes: cProfile of Coupling.update on the bench's
paper-resolution still-water bed (the bed comes from the cache that `sphdem bench coupled`
fills).

    python benchmarks/coupling_profile.py [updates]
"""
import cProfile
import pstats
import sys

from sphdem.app.bench_coupled import PAPER
from sphdem.case.schema import load_case
from sphdem.simulation import Simulation


def main(updates: int = 200) -> None:
    sim = Simulation(load_case("still-water-bed", PAPER + ["output.progress=false"]))
    for _ in range(5):  # compile and build the lists
        sim.advance()
    profile = cProfile.Profile()
    profile.enable()
    for _ in range(updates):
        sim.coupling.update()
    profile.disable()
    pstats.Stats(profile).sort_stats("tottime").print_stats(12)


if __name__ == "__main__":
    main(int(sys.argv[1]) if len(sys.argv) > 1 else 200)
