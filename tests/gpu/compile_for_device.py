"""Compile every kernel of the CUDA backend to PTX for a real device (sm_90, the H100), on a
machine with no GPU: `python tests/gpu/compile_for_device.py` prints each kernel and the size
of its PTX, and exits 1 if one fails. The simulator runs kernels as Python and checks no types;
this compiles them as numba-cuda would on the device, the CPU bodies and laws they call
included. It needs numba-cuda with NVVM (the [cuda] extra) and NUMBA_ENABLE_CUDASIM unset.

The kernels' argument types come from one call of each interface function on a small dam break
(the stress-tensor operator and density diffusion on, so that their branches compile too) and
on the grain impact (one grain on a floor; the grain-grain and wall kernels of each contact
law), the sleepers' kernels and the list builds' kernels on its arrays, the cell sort's kernels
on example arrays, and of each coupling function on a small still-water bed in the averaged
model with Eq. 34 on, with the launches recorded instead of run. numba-cuda asks the current
device for its compute capability when it compiles a device function; with no device, this
script answers 9.0."""
import os
import sys
from types import SimpleNamespace

os.environ["NUMBA_ENABLE_CUDASIM"] = "0"

import numba  # noqa: E402
import numpy as np  # noqa: E402
import numba.cuda.dispatcher as cuda_dispatcher  # noqa: E402
from numba import cuda  # noqa: E402

import sphdem  # noqa: E402
from sphdem.backends import cpu  # noqa: E402
from sphdem.backends import cuda as gpu  # noqa: E402
from sphdem.backends import (cuda_bed, cuda_coupling, cuda_grains, cuda_lists,  # noqa: E402
                             cuda_sleep, cuda_sort)
from sphdem.backends import device  # noqa: E402

COMPUTE_CAPABILITY = (9, 0)
CALLS = ["fluid_pressure", "wall_state", "strain_rate_and_viscosity", "fluid_rates",
         "integrate_fluid", "symplectic_predict", "symplectic_correct", "fluid_extrema",
         "fill_neighbor_table", "move_body", "fluid_bounds", "first_non_finite",
         "add_acceleration", "keep_fluid_out_of_walls", "mark_leaving", "leaving_mass"]
GRAIN_CALLS = ["grain_body_forces", "grain_clear_forces", "grain_first_half", "grain_second_half",
               "first_outside", "add_force_parts", "bond_forces", "wake_by_neighbours",
               "first_moving"]


class Recorder:
    """Stands for a kernel: records the arguments of its launch."""

    launches = {}

    def __init__(self, name, kernel):
        self.name, self.kernel = name, kernel

    def __getitem__(self, config):
        def launch(*args):
            Recorder.launches[self.name] = (self.kernel, args)
        return launch


def record_module_launches(module) -> None:
    """A kernel module's kernels as Recorders."""
    for name in dir(module):
        value = getattr(module, name)
        if name.endswith("_kernel") and hasattr(value, "py_func"):
            setattr(module, name, Recorder(name, value))


def record_grain_launches() -> None:
    """The grains' kernels (backends/cuda_grains.py) as Recorders, one per contact law too."""
    record_module_launches(cuda_grains)
    record_module_launches(cuda_sleep)
    for label, table in (("_grain_contact_kernel", cuda_grains.CONTACT_KERNELS),
                         ("_grain_wall_kernel", cuda_grains.WALL_KERNELS),
                         ("_sleep_load_kernel", cuda_sleep.LOAD_KERNELS)):
        for law, kernel in list(table.items()):
            table[law] = Recorder(f"{label}[{law.py_func.__name__}]", kernel)


def call_grain_kernels() -> None:
    """One call of each grain interface function on the grain impact's system."""
    from sphdem.dem.drivers import EVERY_PAIR
    from sphdem.dem.params import BondRows
    from sphdem.dem.substeps import ForcePart

    sim = sphdem.Simulation(sphdem.load_case("grain-impact", ["output.progress=false",
                                                              "dem.rolling_friction=0.05"]))
    system = sim.grains
    system.prepare()
    arrays, tallies, prm, dt = system.bundle(), system.tallies(), system.params, system.dt
    arguments = {
        "grain_body_forces": (arrays, prm, tallies),
        "grain_clear_forces": (arrays, tallies),
        "grain_first_half": (arrays, 0.5 * dt, dt, prm, system.domain_lo, system.box),
        "grain_second_half": (arrays, dt, prm),
        "first_outside": (arrays.pos, system.domain_lo, system.domain_hi),
        "first_moving": (arrays.vel, arrays.omega),
        "add_force_parts": tuple(ForcePart.zeros(len(arrays.pos)).sums() for _ in range(3)),
        "bond_forces": (arrays, BondRows(system.bond_partner, system.bond_length,
                                         system.bond_intact, system.bond_shear),
                        system.index_of_pid, system.box, dt, prm, system.broken_tension),
    }
    n = len(arrays.pos)
    arguments["wake_by_neighbours"] = (system.contacts.slabs.grains, system.contacts.rows(),
                                       arrays, np.zeros(n, dtype=np.uint8), 1e-3,
                                       np.zeros(n, dtype=np.uint8))
    for name in GRAIN_CALLS:
        getattr(gpu, name)(*arguments[name])
    record_list_kernels(system)
    for law in cuda_grains.CONTACT_KERNELS:
        gpu.add_grain_contacts(arrays, system.contacts.slabs, system.contacts.rows(), system.box,
                               dt, prm, law, tallies, EVERY_PAIR)
        gpu.wall_contact_forces(arrays, system.walls.arrays(), system.wall_contacts.rows(),
                                system.last_contact_duration, dt, prm, law, tallies, EVERY_PAIR)
    call_sleep_kernels(system)


def call_sleep_kernels(system) -> None:
    """One call of each sleepers' function (backends/cuda_sleep.py) on the grain impact's
    arrays, the load kernel for each contact law."""
    from sphdem.dem.sleep import AtRest, CheckArrays, SleepParams

    n = len(system.grains)
    sleep = AtRest(SleepParams(1e-3, 1e-3, 1e-3, 0.1, 9.81), 4)
    sleep._fit(n)
    sp, arrays, tallies = sleep.params, system.grains.arrays(), system.tallies()
    check = CheckArrays(np.zeros(n, dtype=np.uint8), np.zeros(n), np.zeros(n, dtype=np.uint8))
    gpu.mark_resting(arrays, sleep.arrays(), 1e-4, sp, check)
    for law in cuda_sleep.LOAD_KERNELS:
        gpu.add_contact_loads(system.contacts.slabs, arrays, system.contacts.rows(), system.box,
                              system.params, law, check)
    gpu.sleep_decide(arrays, tallies, system.wall_contacts.row, True, sleep.arrays(), check, sp)
    gpu.freeze_tallies(sleep.arrays(), tallies, arrays.elastic_energy)
    gpu.wake_marked(np.zeros(n, dtype=np.uint8), sleep.arrays())


def record_list_kernels(system) -> None:
    """The list builds' kernels (backends/cuda_lists.py) with the grain impact's arrays (their
    functions make device arrays, which this machine cannot)."""
    n = len(system.grains)
    ints, ints32 = np.zeros(n, dtype=np.int64), np.zeros(n, dtype=np.int32)
    rows, table = system.contacts.rows(), system.contacts.table
    wall_rows, walls = system.wall_contacts.rows(), system.walls.arrays()
    examples = {
        "_slab_kernel": (system.grains.pos, 0, 0.0, 0.1, 4, 0.0, 2, ints, ints32, ints),
        "_half_kernel": (table, rows.counts, ints32, 2, False, table, rows.counts,
                         np.zeros(1, dtype=np.int32)),
        "_partner_kernel": (table, rows.counts, system.grains.pid, table.copy()),
        "_carry_kernel": (ints, system.grains.pid, rows, rows),
        "_near_walls_kernel": (system.grains.pos, system.grains.radius, walls, 1e-3, ints32),
        "_carry_walls_kernel": (system.grains.pos, system.grains.radius, walls, 1e-3,
                                wall_rows, wall_rows, system.last_contact_duration),
        "_marked_rows_kernel": (system.contacts.slabs.grains, table, rows.counts,
                                np.zeros(n, dtype=np.uint8), ints),
        "_compact_rows_kernel": (system.contacts.slabs.grains, ints, ints.copy()),
        "_slab_starts_kernel": (system.contacts.slabs.start.astype(np.int64), ints,
                                ints.copy()),
    }
    for name, args in examples.items():
        Recorder.launches[name] = (getattr(cuda_lists, name), args)


def call_coupling_kernels() -> int:
    """One call of each coupling interface function (backends/cuda_coupling.py) on a small
    still-water bed in the averaged model; returns the count of its distinct kernels."""
    from sphdem.coupling.coupler import MOBILISATION_RULES

    record_module_launches(cuda_coupling)
    sim = sphdem.Simulation(sphdem.load_case("still-water-bed", [
        "geometry.tank_width=0.015", "geometry.bed_height=0.005", "geometry.water_depth=0.012",
        "coupling.model=averaged", "coupling.viscous_term=true", "output.progress=false",
        "output.vtk=false", "time.max_steps=1"]))
    sim.advance()
    c, p, system = sim.coupling, sim.particles, sim.grains
    g = system.grains
    fluid, fluid_pairs, grain_pairs = p.arrays(), sim.nbr.pairs(), c.table.pairs()
    box, prm, cprm = sim.box, sim.sph_params, c.params
    n = len(p)
    gpu.fluid_velocity_laplacian(fluid, fluid_pairs, box, prm, np.zeros((n, 3)))
    gpu.grain_fluid_fields(c.active, g.pos, fluid, c.fluid_laplacian, grain_pairs, box, prm,
                           cprm, c.fields(), c.fit_scratch)
    gpu.grain_fluid_forces(c.active, g.arrays(), c.volume, c.fields(), c.grain_sum, cprm,
                           c.forces())
    gpu.spread_reaction(c.active, c.force, c.volume, c.exposed, fluid, grain_pairs, c.fields(),
                        prm, cprm, np.zeros((n, 3)))
    gpu.fluid_porosity(c.active, g.pos, c.volume_fs, fluid, grain_pairs, fluid_pairs, box, prm,
                       cprm)
    gpu.grain_volume_near_fluid(c.active, c.volume_fs, c.mobilised, grain_pairs, c.fields(),
                                np.zeros(n), np.zeros(n))
    gpu.suspended_fraction_field(fluid, fluid_pairs, box, prm, np.zeros(n), np.zeros(n),
                                 np.zeros(n))
    gpu.mobilised_grains(c.exposed, g.kind, system.contact_count, system.sliding_count, g.vel,
                         MOBILISATION_RULES["moving"], 1e-4, c.mobilised)
    gpu.exposed_grains(c.active, c.fluid_neighbours, c.exposed)
    from sphdem.coupling.bed import NO_SURFACE
    gpu.returning_grains(c.active, c.exposed, g.kind, g.pos, NO_SURFACE, c.returns)
    gpu.shift_external_force(g.force, g.external_force, c.force)
    grid, order, cell_start = cpu.cell_sort(g.pos, 2.0 * sim.h, system.domain_lo,
                                            system.domain_hi, system.periodic, sim.dim)
    gpu.grain_solid_sums(g.pos, c.volume_fs, c.near_fluid, grid.sorted_cells(order, cell_start),
                         prm, c.grain_sum)
    record_lattice_kernels(g.pos, c.volume_fs, c.near_fluid, sim.h / 8, prm, system.domain(),
                           c.grain_sum)
    gpu.grains_at_rest(g.kind, system.contact_count, system.sliding_count,
                       np.zeros(len(g), dtype=np.bool_))
    gpu.set_rows(g.external_force, c.force)
    return sum(1 for name in dir(cuda_coupling) if name.endswith("_kernel"))


def record_lattice_kernels(gpos, volume, needed, spacing, prm, domain, grain_sum) -> None:
    """The lattice grain sums' kernels with the host's lattice arrays (their function makes its
    arrays on the device, which this machine cannot)."""
    from sphdem.coupling.porosity_lattice import lattice_setup, point_bounds

    grid, stencil, reach = lattice_setup(*point_bounds(gpos), spacing, prm, domain)
    nodes = grid.nodes()
    shape = tuple(int(m) for m in grid.shape)
    lattice, read, smoothed = np.zeros(shape), np.zeros(shape, dtype=np.bool_), np.zeros(shape)
    examples = {
        "_clear_lattice_kernel": (lattice, read),
        "_spread_kernel": (gpos, volume, needed, nodes, lattice, read),
        "_smooth_kernel": (lattice, stencil, reach, nodes.shape, nodes.wrap, read, smoothed),
        "_lattice_sums_kernel": (gpos, volume, needed, nodes, stencil, reach, smoothed,
                                 grain_sum),
    }
    for name, args in examples.items():
        Recorder.launches[name] = (getattr(cuda_coupling, name).kernel, args)


def record_sort_kernels() -> int:
    """The cell sort's and re-sort's kernels (backends/cuda_sort.py) with example arguments of
    the types their launches take (their functions make device arrays, which this machine
    cannot); returns their count."""
    pos, ints = np.zeros((4, 3)), np.zeros(4, dtype=np.int64)
    examples = {
        "_point_bounds_kernel": (pos, np.zeros(6)),
        "set_values_kernel[int64]": (ints, 0),
        "_cell_ids_kernel": (pos, np.zeros(3), 0.1, ints[:3].copy(), np.zeros(3), ints),
        "_scan_block_kernel": (ints, ints),
        "_add_block_offsets_kernel": (ints, ints),
        "_place_kernel": (ints, ints, ints),
        "_order_cells_kernel": (ints, ints),
        "_take_rows_kernel": (pos, ints, pos),
        "_take_rows_kernel[int8]": (np.zeros((4, 1), dtype=np.int8), ints,
                                    np.zeros((4, 1), dtype=np.int8)),
        "_flag_kernel": (np.zeros(4, dtype=np.int32), ints),
        "_compact_kernel": (np.zeros(4, dtype=np.int32), ints, ints),
        "_mark_kernel": (ints, np.zeros(4, dtype=np.bool_)),
        "_number_kernel": (ints, np.zeros(4, dtype=np.int32)),
        "_key_count_kernel": (ints, ints),
        "set_values_kernel[int32]": (np.zeros(4, dtype=np.int32), -1),
        "set_values_kernel[float64]": (np.zeros(4), -np.inf),
        "set_values_kernel[int8]": (np.zeros(4, dtype=np.int8), 1),
        "set_values_kernel[int16]": (np.zeros(4, dtype=np.int16), -1),
        "set_values_kernel[uint8]": (np.zeros(4, dtype=np.uint8), 0),
    }
    for name, args in examples.items():
        Recorder.launches[name] = (getattr(cuda_sort, name.split("[")[0]), args)
    # the coupling's row marks make their output on the device too
    Recorder.launches["_near_fluid_kernel"] = (
        cuda_coupling._near_fluid_kernel.kernel,
        (np.zeros((4, 2), dtype=np.int32), np.zeros(4, dtype=np.int32),
         np.zeros(4, dtype=np.int8), np.zeros(4, dtype=np.bool_)))
    return len(examples)


def record_bed_kernels() -> int:
    """The bed boundary's kernels (backends/cuda_bed.py) with example arguments of the types
    their launches take (their functions make device arrays, which this machine cannot), the
    row stack for each dtype of the particles' arrays (their fill is cuda_sort's
    set_values_kernel, among the sort's); returns their count."""
    from sphdem.coupling.bed import BedLevels, SurfaceGrid

    pos, ints, tops = np.zeros((4, 3)), np.zeros(4, dtype=np.int64), np.zeros((3, 2))
    surface = SurfaceGrid(tops, np.zeros(2, dtype=np.int64), np.zeros(3), 0.01, True)
    layout = BedLevels(4, 1e-3, 0.0)
    flags, occupied = np.zeros(4, dtype=np.bool_), np.zeros(24, dtype=np.uint8)
    examples = {
        "_slow_kernel": (np.zeros(4, dtype=np.int8), np.zeros(4, dtype=np.int32), pos, 0.02,
                         flags),
        "_column_tops_kernel": (pos, np.zeros(4), flags, np.zeros(2), surface, tops),
        "_hold_kernel": (tops, tops.copy(), tops.copy(), 0.1, 0.1),
        "_highest_kernel": (tops, np.zeros(1)),
        "_fluid_cells_kernel": (pos, np.zeros(4, dtype=np.int8), surface, layout, occupied),
        "_node_flags_kernel": (surface, layout, occupied, np.zeros(24, dtype=np.bool_)),
        "_nodes_kernel": (ints, surface, layout, 5, pos, ints),
        "_flag_values_kernel": (np.zeros(4, dtype=np.int8), 3, False, flags),
    }
    for dtype in (np.float64, np.int8, np.int16, np.int64):
        rows = np.zeros((4, 1), dtype=dtype)
        examples[f"_stack_kernel[{dtype.__name__}]"] = (rows, rows[:2], np.zeros((6, 1), dtype))
    for name, args in examples.items():
        Recorder.launches[name] = (getattr(cuda_bed, name.split("[")[0]), args)
    return len(examples)


def main() -> int:
    cuda_dispatcher.get_current_device = lambda: SimpleNamespace(
        compute_capability=COMPUTE_CAPABILITY)
    device.DeviceMirror.device = lambda self, value: value
    device.DeviceMirror.wrote = lambda self, *written: None
    device.DeviceMirror.fresh = lambda self, value: value

    def reduced(self, kernel, n, args, start):
        kernel[1, 1](*args, np.asarray(start))
        return np.asarray(start)

    device.DeviceMirror.reduced = reduced
    for name in dir(gpu):
        if name.endswith("_kernel"):
            setattr(gpu, name, Recorder(name, getattr(gpu, name)))
    record_grain_launches()
    case = sphdem.load_case("dam-break", ["sph.dx=0.1", "sph.viscous_operator=stress",
                                          "output.progress=false", "output.vtk=false"])
    sim = sphdem.Simulation(case)
    sim.advance()
    p, pairs = sim.particles, sim.nbr.pairs()
    fluid, level = p.arrays(), p.saved_level()
    arguments = {
        "fluid_pressure": (fluid, sim.sph_params),
        "wall_state": (fluid, pairs, sim.box, sim.wall_acc, sim.sph_params),
        "strain_rate_and_viscosity": (fluid, pairs, sim.box, sim.sph_params,
                                      sim.rheology_params),
        "fluid_rates": (fluid, pairs, sim.box, sim.sph_params),
        "integrate_fluid": (fluid, level, 1e-5, False, sim.domain_lo, sim.box),
        "symplectic_predict": (fluid, level, 1e-5, sim.domain_lo, sim.box),
        "symplectic_correct": (fluid, level, 1e-5, sim.domain_lo, sim.box),
        "fluid_extrema": (p.acc, p.vel, p.viscosity, p.rho, p.kind),
    }
    grid, order, cell_start = cpu.cell_sort(p.pos, sim.cutoff, sim.domain_lo, sim.domain_hi,
                                            sim.periodic, sim.dim)
    arguments["fill_neighbor_table"] = (p.pos, p.pos, grid.sorted_cells(order, cell_start),
                                        sim.cutoff, True, pairs)
    arguments["move_body"] = (p.pos, p.vel, p.pos_ref, p.body, 0, np.zeros(3), np.zeros(3))
    arguments["fluid_bounds"] = (p.pos, p.kind, np.empty(3), np.empty(3))
    arguments["first_non_finite"] = (p.acc, p.vel)
    arguments["add_acceleration"] = (p.acc, p.coupling_acc)
    from sphdem.dem.walls import PlaneWalls
    walls = PlaneWalls()
    walls.add("floor", (0, 0, 0), (0, 0, 1), solid=True)
    arguments["keep_fluid_out_of_walls"] = (fluid, walls.arrays(), walls.solid, 1e-3, 1e-2,
                                            np.zeros(len(p), dtype=np.uint8))
    codes = np.zeros(len(p), dtype=np.int8)
    arguments["mark_leaving"] = (p.pos, p.kind, sim.outflow_check, codes)
    arguments["leaving_mass"] = (codes, p.mass, 1)
    for name in CALLS:
        getattr(gpu, name)(*arguments[name])
    call_grain_kernels()
    coupling_kernels = call_coupling_kernels()
    sort_kernels = record_sort_kernels()  # after the coupling's: it adds one of theirs
    bed_kernels = record_bed_kernels()
    failed = 0
    for name, (kernel, args) in sorted(Recorder.launches.items()):
        types = tuple(numba.typeof(a) for a in args)
        try:
            ptx, _ = cuda.compile_ptx(kernel.py_func, types, cc=COMPUTE_CAPABILITY)
            print(f"{name:40s} PTX {len(ptx):8d} characters")
        except Exception as err:  # report every kernel, then fail
            failed += 1
            print(f"{name:40s} FAILED: {type(err).__name__}: {str(err)[:2000]}")
    print(f"{len(Recorder.launches)} kernels, {failed} failed")
    expected = len(CALLS) + len(GRAIN_CALLS) + len(cuda_grains.CONTACT_KERNELS) + len(
        cuda_grains.WALL_KERNELS) + coupling_kernels + sort_kernels + bed_kernels + sum(
        1 for name in dir(cuda_lists) if name.endswith("_kernel")) + len(
        cuda_sleep.LOAD_KERNELS) + sum(1 for name in dir(cuda_sleep) if name.endswith("_kernel"))
    return 1 if failed or len(Recorder.launches) < expected else 0


if __name__ == "__main__":
    sys.exit(main())
