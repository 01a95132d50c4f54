"""A/B of the grains' Verlet-list buffers (docs/performance.md): from a checkpoint of a wall-jet
run (the eroding bed), fluid steps with the list's arrays mapped afresh at every build (as
before) and reused from the build before last, alternating in one process; prints the
`grain list` time per fluid step of each. Usage: python benchmarks/list_buffers_ab.py CKPT"""
import sys

import numpy as np

from sphdem.bench_coupled import coupled_simulation
from sphdem.dem.contacts import ContactList

STEPS = 60
reused = ContactList._buffers


def fresh(self, n, capacity):
    self._spare = None
    return (np.zeros((n, capacity), dtype=np.int32), np.zeros(n, dtype=np.int32),
            np.zeros((n, capacity, 3)), np.zeros((n, capacity), dtype=np.uint8))


if __name__ == "__main__":
    sim = coupled_simulation("wall-jet", [], sys.argv[1])
    for _ in range(3):
        sim.advance()
    for label, buffers in (("fresh", fresh), ("reused", reused)) * 2:
        ContactList._buffers = buffers
        timers = sim.grains.timers
        timers.seconds.clear()
        builds = sim.grains.contacts.builds
        for _ in range(STEPS):
            sim.advance()
        per_build = timers.seconds["grain list"] / max(sim.grains.contacts.builds - builds, 1)
        print(f"{label:6s}: grain list {1e3 * timers.seconds['grain list'] / STEPS:.2f} ms per "
              f"fluid step, {sim.grains.contacts.builds - builds} builds, "
              f"{1e3 * per_build:.2f} ms per build", flush=True)
