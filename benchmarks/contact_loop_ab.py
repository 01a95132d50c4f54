"""A/B of the grain contact loop in one process (docs/performance.md): the kernel of a saved
copy (src/sphdem/dem/_ab_old_drivers.py, e.g. `git show REV:src/sphdem/dem/drivers.py`, with
its `.contact` import pointed at a copy `_ab_old_contact.py`) against the current one,
alternating, on a settled bed of the DEM bench.

    python benchmarks/contact_loop_ab.py [LABEL] [REPEATS]      (LABEL default bed-2d-50k)
"""
import sys
import time

import numpy as np

from sphdem.bench_dem import CASES, tiled_bed
from sphdem.case.grain_builders import grain_system
from sphdem.dem import _ab_old_drivers as old
from sphdem.dem import drivers as new
from sphdem.state import Grains

if __name__ == "__main__":
    label = sys.argv[1] if len(sys.argv) > 1 else "bed-2d-50k"
    repeats = int(sys.argv[2]) if len(sys.argv) > 2 else 40
    _, dim, nx, ny, _ = next(c for c in CASES if c[0] == label)
    case, state, walls, lo, hi, periodic = tiled_bed(dim, nx, ny)
    system = grain_system(case, Grains.from_persistent(state), walls, lo, hi, periodic=periodic)
    system.restore(state, {})
    system.run(20)
    g, c = system.grains, system.contacts

    def call(module):
        shear, active = c.shear.copy(), c.active.copy()
        out = [np.zeros_like(g.force), np.zeros_like(g.torque), np.zeros(len(g)),
               np.zeros(len(g), np.int32), np.zeros(len(g), np.int32)]
        start = time.perf_counter()
        module.grain_contact_forces(g.pos, g.vel, g.omega, g.radius, g.mass, g.inertia, g.kind,
                                    g.external_force, c.table, c.counts, shear, active,
                                    system.box, system.dt, system.params, *out)
        return time.perf_counter() - start, out, shear

    _, ref, ref_shear = call(old)
    _, got, got_shear = call(new)
    for a, b in zip(ref + [ref_shear], got + [got_shear]):
        assert np.allclose(a, b, rtol=1e-12, atol=1e-300), "the kernels disagree"
    times = {"old": [], "new": []}
    for _ in range(repeats):
        for name, module in (("old", old), ("new", new)):
            times[name].append(call(module)[0])
    o, n = np.median(times["old"]), np.median(times["new"])
    print(f"{label}: {len(g)} grains, contact loop old {o * 1e3:.3f} ms, new {n * 1e3:.3f} ms, "
          f"ratio {n / o:.3f}; largest force difference "
          f"{np.abs(ref[0] - got[0]).max() / np.abs(ref[0]).max():.1e} of the largest force")
