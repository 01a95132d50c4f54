"""A/B of the grains' wall candidates (docs/performance.md): on the wall jet's bed (the `paper`
preset by default, or the preset given as the first argument), times the wall contacts of every
grain against every wall (all pairs visited, as before) against those of the candidate pairs
only (mark_wall_candidates), alternating, and checks that both give the same forces."""
import sys
import time

import numpy as np

import sphdem
from sphdem.dem.drivers import wall_contact_forces

REPEATS = 50


def wall_pass(system, near, force, torque, energy):
    g, w = system.grains, system.walls
    counts = np.zeros(len(g), dtype=np.int32)
    sliding = np.zeros(len(g), dtype=np.int32)
    seconds = 0.0
    for _ in range(REPEATS):
        force[:] = 0.0
        torque[:] = 0.0
        energy[:] = 0.0
        counts[:] = 0
        # copies, made before the clock starts: the springs must not advance between repeats
        springs = (system.wall_shear.copy(), system.wall_contact_age.copy(),
                   system.last_contact_duration.copy())
        start = time.perf_counter()
        wall_contact_forces(g.pos, g.vel, g.omega, g.radius, g.mass, g.inertia, g.kind,
                            w.point, w.normal, w.velocity, w.lo, w.hi, near, *springs,
                            system.dt, system.params, force, torque, energy, counts, sliding)
        seconds += time.perf_counter() - start
    return seconds / REPEATS


if __name__ == "__main__":
    preset = sys.argv[1] if len(sys.argv) > 1 else "paper"
    case = sphdem.load_case("wall-jet", [f"case.preset={preset}", "output.progress=false"])
    sim = sphdem.Simulation(case)
    sim.advance()
    system = sim.grains
    n = len(system.grains)
    every = np.ones_like(system.near_wall)
    results = {}
    for label, near in (("all pairs", every), ("candidates", system.near_wall)) * 2:
        out = (np.zeros((n, 3)), np.zeros((n, 3)), np.zeros(n))
        seconds = wall_pass(system, near, *out)
        results.setdefault(label, []).append((seconds, out))
    same = np.array_equal(results["all pairs"][0][1][0], results["candidates"][0][1][0])
    a = min(s for s, _ in results["all pairs"])
    b = min(s for s, _ in results["candidates"])
    print(f"{n} grains, {len(system.walls)} walls, {int(system.near_wall.sum())} candidate pairs; "
          f"wall contacts per sub-step: all pairs {1e3 * a:.3f} ms, candidates {1e3 * b:.3f} ms "
          f"(ratio {b / a:.2f}); same forces: {same}")
