"""A loop of another revision against this tree's, in one process, on copies of one state, in
alternating blocks, and whether the two copies stay bit-identical:

    git show REV:src/sphdem/sph/drivers.py > /tmp/old_sph_drivers.py
    python benchmarks/loop_ab.py fluid /tmp/old_sph_drivers.py [dam|wall-jet] \
        [both|wall|strain|rates]
    git show REV:src/sphdem/dem/drivers.py > /tmp/old_dem_drivers.py
    python benchmarks/loop_ab.py grains /tmp/old_dem_drivers.py
    git show REV:src/sphdem/neighbors.py > /tmp/old_neighbors.py
    python benchmarks/loop_ab.py neighbours /tmp/old_neighbors.py
    python benchmarks/loop_ab.py cell-sort /tmp/old_neighbors.py
    git show REV:src/sphdem/dem/contacts.py > /tmp/old_dem_contacts.py
    python benchmarks/loop_ab.py grain-list /tmp/old_dem_contacts.py
    git show REV:src/sphdem/dem/wall_contacts.py > /tmp/old_dem_wall_contacts.py
    python benchmarks/loop_ab.py wall-list /tmp/old_dem_wall_contacts.py
    python benchmarks/loop_ab.py grain-body /tmp/old_dem_drivers.py
    git show REV:src/sphdem/dem/integrator.py > /tmp/old_dem_integrator.py
    python benchmarks/loop_ab.py grain-drift /tmp/old_dem_integrator.py
    git show REV:src/sphdem/coupling/drivers.py > /tmp/old_coupling_drivers.py
    python benchmarks/loop_ab.py coupling /tmp/old_coupling_drivers.py \
        [fields|forces|reaction|porosity|laplacian|suspended] [wall-jet|CASE]

`fluid`: wall_state and strain_rate_and_viscosity (both), one of them, or fluid_rates (rates) on
the 28k 2D dam break of `sphdem bench sph` (or the coarse wall jet) after 3 steps, 9 blocks of
20 calls; `grains`: the linear contact pass (both colours) on the 2D 50k bed of `sphdem bench
dem`, 9 blocks of 50 passes; `grain-body`, `grain-drift`: the body forces, and the first half of
Verlet (kick and drift), on the same bed, 9 blocks of 50 calls; `coupling`: one coupling loop on
the coarse wall jet in the averaged model (or the named case) after 3 steps, 9 blocks of 20
calls, its outputs filled with NaN first; `neighbours`: fill_neighbor_table on the 28k dam break
after 3 steps, 9 blocks of 20 fills; `cell-sort`: cell_sort (grid and counting sort) on the same
particles, 9 blocks of 20 sorts; `grain-list`, `wall-list`: the contact list's build loops
(slab_indices, keep_half, transfer_history, partner_ids), or the wall marking's
(count_near_walls, carry_wall_springs), on the 2D 50k bed after 20 sub-steps, 9 blocks of 20. The old file is loaded as a module of the same package, so
its relative imports resolve against this tree. Prints each side's median and minimum [ms] and
the per-block ratio new / old, median [min, max]."""
import importlib.util
import sys
import time

import numpy as np

import sphdem
from sphdem.app.bench import _dam_break_2d
from sphdem.app.bench_dem import tiled_bed
from sphdem.case.grain_builders import grain_system
from sphdem.dem.drivers import EVERY_PAIR
from sphdem.state import Grains

BLOCKS = 9


def load_old(path: str, package: str):
    name = f"{package}._loop_ab_old"
    spec = importlib.util.spec_from_file_location(name, path)
    module = importlib.util.module_from_spec(spec)
    sys.modules[name] = module
    spec.loader.exec_module(module)
    return module


def fluid_case(which_case: str, old_path: str, which: str):
    from sphdem.sph import drivers as new
    old = load_old(old_path, "sphdem.sph")
    overrides = ["output.progress=false"]
    if which_case == "dam":
        sim = sphdem.Simulation(sphdem.load_case("dam-break", _dam_break_2d(0.00894) + overrides))
    else:
        sim = sphdem.Simulation(sphdem.load_case("wall-jet", ["case.preset=coarse",
                                                             "output.vtk=false"] + overrides))
    for _ in range(3):
        sim.advance()
    base = sim.particles.arrays()

    def state():
        return base._replace(pressure=base.pressure.copy(), rho=base.rho.copy(),
                             ghost_vel=base.ghost_vel.copy(), shear_rate=base.shear_rate.copy(),
                             viscosity=base.viscosity.copy(), stress=base.stress.copy(),
                             spin=base.spin.copy(), acc=base.acc.copy(),
                             drho=base.drho.copy(), pressure_acc=base.pressure_acc.copy())

    pairs, box, prm = sim.nbr.pairs(), sim.box, sim.sph_params

    def run(module, fluid):
        if which in ("both", "wall"):
            module.wall_state(fluid, pairs, box, sim.wall_acc, prm)
        if which in ("both", "strain"):
            module.strain_rate_and_viscosity(fluid, pairs, box, prm, sim.rheology_params)
        if which == "rates":
            module.fluid_rates(fluid, pairs, box, prm)

    return old, new, state, run, 20, lambda a, b: all(np.array_equal(x, y) for x, y in zip(a, b))


def settled_bed_2d():
    """The 2D 50k bed of `sphdem bench dem`, restored and stepped 20 sub-steps."""
    case, saved, walls, lo, hi, periodic = tiled_bed(2, 25, 1)
    system = grain_system(case, Grains.from_persistent(saved), walls, lo, hi, periodic=periodic)
    system.restore(saved, {})
    system.run(20)
    return system


def grains_case(old_path: str):
    from sphdem.dem import drivers as new
    old = load_old(old_path, "sphdem.dem")
    system = settled_bed_2d()
    order = system.contacts.slabs.order()

    def state():
        g = system.bundle()
        r = system.contacts.rows()
        t = system.tallies()
        return (g._replace(force=g.force.copy(), torque=g.torque.copy(),
                           elastic_energy=g.elastic_energy.copy()),
                r._replace(shear=r.shear.copy(), active=r.active.copy()),
                t._replace(contacts=t.contacts.copy(), sliding=t.sliding.copy()))

    def run(module, st):
        for colour in (0, 1):
            # before session 20 the pass took the slabs' two arrays, not params.SlabOrder
            slabs = (order,) if module.linear_contact_pass.py_func.__code__.co_argcount == 9 \
                else tuple(order)
            module.linear_contact_pass(colour, *slabs, st[0], st[1], system.box, system.dt,
                                       system.params, st[2], EVERY_PAIR)

    def same(a, b):
        return all(np.array_equal(x, y) for part_a, part_b in zip(a, b)
                   for x, y in zip(part_a, part_b))

    return old, new, state, run, 50, same


def grain_list_case(old_path: str, which: str):
    """The contact list's build loops (dem/contacts.py: slab_indices, keep_half, partner_ids,
    transfer_history) or the wall marking's (dem/wall_contacts.py: count_near_walls,
    carry_wall_springs) on the 2D 50k bed after 20 sub-steps, 9 blocks of 20 builds."""
    from sphdem.dem import contacts, wall_contacts
    from sphdem.dem.params import ContactRows, WallRows
    new = contacts if which == "grain-list" else wall_contacts
    old = load_old(old_path, "sphdem.dem")
    system = settled_bed_2d()
    g, c, wc = system.grains, system.contacts, system.wall_contacts
    full_table, full_counts = c._full
    slabs = c.slabs
    old_rows = ContactRows(c.partner_pids(g.pid), c.counts, c.shear, c.active)
    identity = np.arange(len(g), dtype=np.int64)
    wall_arrays, margin = system.walls.arrays(), system.skin

    def state():
        if which == "grain-list":
            return (np.empty_like(c.table), np.empty_like(c.counts), np.empty_like(c.shear),
                    np.empty_like(c.active), np.empty_like(c.table), np.empty_like(slabs.slab_of))
        return (np.zeros(len(g), dtype=np.int32), np.zeros_like(wc.shear),
                np.zeros_like(wc.age), np.zeros_like(wc.near),
                system.last_contact_duration.copy())

    def run(module, st):
        if which == "grain-list":
            table, counts, shear, active, ids, slab_of = st
            module.slab_indices(g.pos, 0, 0.0, system.cutoff, 1000, 0.0, 10, slab_of)
            module.keep_half(full_table, full_counts, slabs.slab_of, slabs.count, slabs.wrap,
                             table, counts)
            module.transfer_history(identity, g.pid, old_rows,
                                    ContactRows(table, counts, shear, active))
            module.partner_ids(table, counts, g.pid, ids)
        else:
            near_count, shear, age, near, duration = st
            module.count_near_walls(g.pos, g.radius, wall_arrays, margin, near_count)
            module.carry_wall_springs(g.pos, g.radius, wall_arrays, margin, wc.rows(),
                                      WallRows(wc.row, near, shear, age), duration)

    def same(a, b):
        if which == "grain-list":  # the entries past each row's count are never written
            live = np.arange(a[0].shape[1])[None, :] < a[1][:, None]
            return (np.array_equal(a[1], b[1]) and np.array_equal(a[0][live], b[0][live])
                    and np.array_equal(a[2][live], b[2][live])
                    and np.array_equal(a[3][live], b[3][live])
                    and np.array_equal(a[4][live], b[4][live]) and np.array_equal(a[5], b[5]))
        return all(np.array_equal(x, y) for x, y in zip(a, b))

    return old, new, state, run, 20, same


def grain_pass_case(old_path: str, which: str):
    """body_forces (dem/drivers.py) or first_half (dem/integrator.py) on the 2D 50k bed."""
    from sphdem.dem import drivers, integrator
    new = drivers if which == "grain-body" else integrator
    old = load_old(old_path, "sphdem.dem")
    system = settled_bed_2d()

    def state():
        g = system.bundle()
        t = system.tallies()
        return (g._replace(pos=g.pos.copy(), vel=g.vel.copy(), omega=g.omega.copy(),
                           force=g.force.copy(), torque=g.torque.copy(),
                           elastic_energy=g.elastic_energy.copy()),
                t._replace(contacts=t.contacts.copy(), sliding=t.sliding.copy()))

    def run(module, st):
        if which == "grain-body":
            module.body_forces(st[0], system.params, st[1])
        else:
            module.first_half(st[0], 1e-9, 1e-9, system.params, system.domain_lo, system.box)

    def same(a, b):
        return all(np.array_equal(x, y) for part_a, part_b in zip(a, b)
                   for x, y in zip(part_a, part_b))

    return old, new, state, run, 50, same


def neighbours_case(old_path: str):
    """fill_neighbor_table over the 28k 2D dam break's particles after 3 steps."""
    import sphdem.neighbors as new
    old = load_old(old_path, "sphdem")
    sim = sphdem.Simulation(sphdem.load_case("dam-break", _dam_break_2d(0.00894)
                                             + ["output.progress=false"]))
    for _ in range(3):
        sim.advance()
    pos = sim.particles.pos
    grid, order, cell_start = new.cell_sort(pos, sim.cutoff, sim.domain_lo, sim.domain_hi,
                                            sim.periodic, sim.dim)
    cells = grid.sorted_cells(order, cell_start)
    shape = sim.nbr.table.shape

    def state():
        return new.Pairs(np.zeros(shape, np.int32), np.zeros(shape[0], np.int32))

    def run(module, pairs):
        module.fill_neighbor_table(pos, pos, cells, sim.cutoff, True, pairs)

    return old, new, state, run, 20, lambda a, b: all(np.array_equal(x, y) for x, y in zip(a, b))


def cell_sort_case(old_path: str):
    """cell_sort (the grid, the counting sort) over the 28k 2D dam break's particles after 3
    steps."""
    import sphdem.neighbors as new
    old = load_old(old_path, "sphdem")
    sim = sphdem.Simulation(sphdem.load_case("dam-break", _dam_break_2d(0.00894)
                                             + ["output.progress=false"]))
    for _ in range(3):
        sim.advance()
    args = (sim.particles.pos, sim.cutoff, sim.domain_lo, sim.domain_hi, sim.periodic, sim.dim)

    def run(module, out):
        out[:] = module.cell_sort(*args)

    def same(a, b):
        return all(np.array_equal(getattr(a[0], f), getattr(b[0], f))
                   for f in ("origin", "shape", "box_length")) and all(
            np.array_equal(x, y) for x, y in zip(a[1:], b[1:]))

    return old, new, lambda: [None, None, None], run, 20, same


def coupling_case(old_path: str, which: str, case_name: str):
    """One coupling loop of coupling/drivers.py (fields, forces, reaction, porosity, laplacian or
    suspended) on the coarse wall jet in the averaged model after 3 steps, 9 blocks of 20 calls."""
    from sphdem.coupling import drivers as new
    old = load_old(old_path, "sphdem.coupling")
    overrides = ["output.progress=false", "output.vtk=false", "coupling.model=averaged"]
    if case_name == "wall-jet":
        overrides.append("case.preset=coarse")
    sim = sphdem.Simulation(sphdem.load_case(case_name, overrides))
    for _ in range(3):
        sim.advance()
    c = sim.coupling
    p = sim.particles
    g = sim.grains.grains
    base_fluid, fluid_pairs, grain_pairs = p.arrays(), sim.nbr.pairs(), c.table.pairs()
    box, prm, cprm = sim.box, sim.sph_params, c.params
    base_fields, base_forces = c.fields(), c.forces()

    def copied(bundle):
        return bundle._replace(**{name: value.copy() for name, value in bundle._asdict().items()
                                  if isinstance(value, np.ndarray)})

    def poisoned(values):
        values[...] = np.nan if values.dtype.kind == "f" else -7

    def state():
        """Copies of the state, the loop's outputs filled with NaN (or -7): a loop that left an
        output as it was would otherwise read as bit-identical to one that wrote it."""
        st = (copied(base_fluid), copied(base_fields), copied(base_forces),
              np.zeros_like(p.vel), np.zeros(len(p)), np.zeros(len(p)))
        written = {"fields": tuple(st[1]), "forces": tuple(st[2]), "reaction": (st[3],),
                   "porosity": (st[0].porosity,), "laplacian": (st[3],),
                   "suspended": (st[0].sediment_fraction,)}[which]
        for values in written:
            poisoned(values)
        return st

    def run(module, st):
        fluid, fields, forces, vector, first, second = st
        if which == "fields":
            module.grain_fluid_fields(c.active, g.pos, fluid, c.fluid_laplacian, grain_pairs,
                                      box, prm, cprm, fields, c.fit_scratch)
        elif which == "forces":
            module.grain_fluid_forces(c.active, g.arrays(), c.volume, fields, c.grain_sum,
                                      cprm, forces)
        elif which == "reaction":
            module.spread_reaction(c.active, base_forces.force, c.volume, c.exposed, fluid,
                                   grain_pairs, fields, prm, cprm, vector)
        elif which == "porosity":
            module.fluid_porosity(c.active, g.pos, c.volume_fs, fluid, grain_pairs, fluid_pairs,
                                  box, prm, cprm)
        elif which == "laplacian":
            module.fluid_velocity_laplacian(fluid, fluid_pairs, box, prm, vector)
        else:
            module.suspended_fraction_field(fluid, fluid_pairs, box, prm, first, second,
                                            fluid.sediment_fraction)

    def same(a, b):
        return all(np.array_equal(x, y, equal_nan=x.dtype.kind == "f")
                   for part_a, part_b in zip(a, b)
                   for x, y in zip(part_a if isinstance(part_a, tuple) else (part_a,),
                                   part_b if isinstance(part_b, tuple) else (part_b,))
                   if isinstance(x, np.ndarray))

    return old, new, state, run, 20, same


def main(argv) -> None:
    if argv[0] == "neighbours":
        old, new, state, run, calls, same = neighbours_case(argv[1])
    elif argv[0] == "cell-sort":
        old, new, state, run, calls, same = cell_sort_case(argv[1])
    elif argv[0] == "fluid":
        old, new, state, run, calls, same = fluid_case(argv[2] if len(argv) > 2 else "dam",
                                                      argv[1], argv[3] if len(argv) > 3 else "both")
    elif argv[0] == "coupling":
        old, new, state, run, calls, same = coupling_case(
            argv[1], argv[2] if len(argv) > 2 else "fields",
            argv[3] if len(argv) > 3 else "wall-jet")
    elif argv[0] in ("grain-list", "wall-list"):
        old, new, state, run, calls, same = grain_list_case(argv[1], argv[0])
    elif argv[0] in ("grain-body", "grain-drift"):
        old, new, state, run, calls, same = grain_pass_case(argv[1], argv[0])
    else:
        old, new, state, run, calls, same = grains_case(argv[1])
    a, b = state(), state()
    run(old, a)
    run(new, b)  # compiled; one call each
    times = {"old": [], "new": []}
    for block in range(BLOCKS):
        sides = [("old", old, a), ("new", new, b)]
        for label, module, st in sides if block % 2 == 0 else sides[::-1]:
            start = time.perf_counter()
            for _ in range(calls):
                run(module, st)
            times[label].append((time.perf_counter() - start) / calls * 1e3)
    ratio = [n / o for o, n in zip(times["old"], times["new"])]
    for label, values in times.items():
        print(f"{label} ms: median {np.median(values):.3f}  min {min(values):.3f}")
    print(f"new / old per block: median {np.median(ratio):.3f} [{min(ratio):.3f}, "
          f"{max(ratio):.3f}]  bit-identical: {same(a, b)}")


if __name__ == "__main__":
    main(sys.argv[1:])
