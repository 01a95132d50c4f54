"""Two source trees' runs of one case, compared bit for bit: whether a change left a run as it
was (a new loop that should reproduce the old one).

    git worktree add /tmp/old REV
    python benchmarks/tree_ab.py run /tmp/old/src wall-jet 4000 /tmp/old.npz \
        --set case.preset=coarse
    python benchmarks/tree_ab.py run src wall-jet 4000 /tmp/new.npz --set case.preset=coarse
    python benchmarks/tree_ab.py compare /tmp/old.npz /tmp/new.npz

`run` imports sphdem from the given tree, runs the case STEPS steps and saves the particles'
positions, velocities and kinds (sorted by kind, x and z, so that a different order or new ids
of the same particles compare equal), the grains' positions and velocities and the time;
it prints the wall time, the fluid list rebuilds and the particle count. `compare` says, array
by array, whether the two are identical, and the largest difference where not."""
import sys
import time


def run(tree: str, case: str, steps: int, out: str, overrides: list) -> None:
    sys.path.insert(0, tree)
    import numpy as np
    import sphdem

    sim = sphdem.Simulation(sphdem.load_case(case, ["output.progress=false",
                                                    "output.vtk=false"] + overrides))
    start = time.perf_counter()
    for _ in range(steps):
        sim.advance()
    wall = time.perf_counter() - start
    sim.state_on_host()
    p = sim.particles
    order = np.lexsort((p.pos[:, 2], p.pos[:, 0], p.kind))
    arrays = {"pos": p.pos[order], "vel": p.vel[order], "kind": p.kind[order],
              "time": np.array(sim.time)}
    if sim.grains is not None:
        arrays.update(grain_pos=sim.grains.grains.pos, grain_vel=sim.grains.grains.vel)
    np.savez(out, **arrays)
    print(f"{sphdem.__file__}: {steps} steps to t = {sim.time:.6g} s in {wall:.1f} s, "
          f"{sim.rebuilds} fluid list rebuilds, {len(p)} particles")


def compare(first: str, second: str) -> int:
    import numpy as np

    a, b = np.load(first), np.load(second)
    same = True
    for name in sorted(set(a.files) | set(b.files)):
        if name not in a.files or name not in b.files:
            print(f"{name}: in one file only")
            same = False
            continue
        x, y = a[name], b[name]
        if x.shape != y.shape:
            print(f"{name}: shapes {x.shape} and {y.shape}")
            same = False
        elif np.array_equal(x, y):
            print(f"{name}: identical")
        else:
            print(f"{name}: differs by up to {np.abs(x.astype(float) - y).max():.3g}")
            same = False
    return 0 if same else 1


def main(argv) -> int:
    if argv[:1] == ["run"] and len(argv) >= 5:
        overrides = [value for flag, value in zip(argv[5::2], argv[6::2]) if flag == "--set"]
        run(argv[1], argv[2], int(argv[3]), argv[4], overrides)
        return 0
    if argv[:1] == ["compare"] and len(argv) == 3:
        return compare(argv[1], argv[2])
    print(__doc__)
    return 2


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
