"""Where the wall guard acts: a wall-jet run with every correction printed (time, step, the
particle's position before and after, velocity, pressure, eps, and its signed distance to each
solid wall face), or, with --restart, a run continued from its last checkpoint with the water
in a box logged at every step from T0 and the history of each corrected particle printed.

    python benchmarks/guard_log.py OUT key=value ...
    python benchmarks/guard_log.py --restart RUN T0 T1 XMIN XMAX ZMIN ZMAX

(docs/validation.md, the averaged model's corrections.)"""
import sys

import numpy as np

import sphdem
from sphdem.backends import cpu
from sphdem.runner import Runner

GUARD = cpu.keep_fluid_out_of_walls
#: the columns of a watched particle's history
COLUMNS = ("t", "x", "z", "vx", "ax", "pressure_ax", "coupling_ax", "P", "eps", "rho")


def face_gaps(walls, solid, point):
    return [(w, round(float(np.dot(point - walls.point[w], walls.normal[w])), 6))
            for w in range(len(solid)) if solid[w]]


def logging_guard(state, box=None, t0=np.inf):
    history = {}

    def guard(fluid, walls, solid, allowance, depth, corrected):
        sim = state["sim"]
        p = sim.particles
        if box is not None and sim.time >= t0:
            x_lo, x_hi, z_lo, z_hi = box
            inside = ((p.pos[:, 0] > x_lo) & (p.pos[:, 0] < x_hi) & (p.pos[:, 2] > z_lo)
                      & (p.pos[:, 2] < z_hi) & (p.kind == 0))
            for i in np.flatnonzero(inside):
                history.setdefault(int(p.pid[i]), []).append(
                    (sim.time, p.pos[i, 0], p.pos[i, 2], p.vel[i, 0], p.acc[i, 0],
                     p.pressure_acc[i, 0], p.coupling_acc[i, 0], p.pressure[i], p.porosity[i],
                     p.rho[i]))
        before = fluid.pos.copy()
        count = GUARD(fluid, walls, solid, allowance, depth, corrected)
        for i in np.flatnonzero(np.any(fluid.pos != before, axis=1)):
            pid = int(p.pid[i])
            print(f"CORRECTION t={sim.time:.6f} step={sim.step} pid={pid} "
                  f"before={before[i].round(6).tolist()} after={fluid.pos[i].round(6).tolist()} "
                  f"vel={p.vel[i].round(4).tolist()} P={float(p.pressure[i]):.1f} "
                  f"eps={float(p.porosity[i]):.3f} gaps={face_gaps(walls, solid, before[i])}",
                  flush=True)
            if pid in history:
                print("  " + " ".join(COLUMNS))
                for row in history[pid][-40::2]:
                    print("  " + " ".join(f"{v:.5g}" for v in row), flush=True)
        return count

    return guard


def main(argv) -> int:
    state = {}
    if argv[0] == "--restart":
        run, t0, t1 = argv[1], float(argv[2]), float(argv[3])
        cpu.keep_fluid_out_of_walls = logging_guard(state, tuple(map(float, argv[4:8])), t0)
        runner = Runner(None, run, restart=True, overrides=[f"time.end={t1}"])
    else:
        cpu.keep_fluid_out_of_walls = logging_guard(state)
        runner = Runner(sphdem.load_case("wall-jet", argv[1:]), argv[0], overwrite=True)
    state["sim"] = runner.sim
    summary = runner.run()
    print("wall-guard corrections:", summary.get("fluid_wall_corrections"), summary.get("status"))
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
