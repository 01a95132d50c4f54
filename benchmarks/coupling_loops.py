"""ms per fluid step of each coupling loop, from a coupled run's checkpoint: every call the
coupling makes to its backend is timed (the eps pass among them, which the run's timers count
under "fluid rates"), over STEPS steps after 5 of warm-up. One process, one model: run it for
each of two checkpoints one after the other to compare them (issue 18, bar 9).

    python benchmarks/coupling_loops.py CHECKPOINT [STEPS]
"""
import collections
import sys
import time

from sphdem.app.bench_coupled import coupled_simulation

WARM_UP_STEPS = 5


class TimedLoops:
    """The backend's loops, each call's seconds added up by name."""

    def __init__(self, backend):
        self.backend = backend
        self.seconds = collections.Counter()
        self.calls = collections.Counter()

    def __getattr__(self, name):
        loop = getattr(self.backend, name)
        if not callable(loop):
            return loop

        def timed(*args, **kwargs):
            start = time.perf_counter()
            result = loop(*args, **kwargs)
            self.seconds[name] += time.perf_counter() - start
            self.calls[name] += 1
            return result
        return timed


def main(checkpoint, steps=300):
    sim = coupled_simulation("wall-jet", [], checkpoint)  # the case comes from the checkpoint
    for _ in range(WARM_UP_STEPS):
        sim.advance()
    loops = TimedLoops(sim.coupling.backend)
    sim.coupling.backend = loops
    sim.timers.seconds.clear()
    start = time.perf_counter()
    for _ in range(steps):
        sim.advance()
    wall = time.perf_counter() - start
    print(f"{sim.case.coupling.model} model, {len(sim.coupling.active)} grains in the coupling, "
          f"{len(sim.particles)} SPH particles, t = {sim.time:.3f} s: {1e3 * wall / steps:.3f} "
          f"ms per step; coupling phase {1e3 * sim.timers.seconds['coupling'] / steps:.3f}")
    for name, seconds in loops.seconds.most_common():
        print(f"  {name:28s} {1e3 * seconds / steps:7.3f} ms per step, "
              f"{loops.calls[name] / steps:.2f} calls per step")


if __name__ == "__main__":
    main(sys.argv[1], *(int(a) for a in sys.argv[2:]))
