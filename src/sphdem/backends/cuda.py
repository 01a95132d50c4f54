"""The CUDA backend (numba-cuda): one GPU thread per particle, running the CPU backend's
particle bodies and laws (backends/device.py says how they are reused, not copied).

It implements the interface's names as kernels (backends/cpu.py, `__all__` below; the grains'
kernels are in backends/cuda_grains.py, the sleepers' in backends/cuda_sleep.py, the
coupling's in backends/cuda_coupling.py, the cell sort's and the rebuilds' row picks in
backends/cuda_sort.py), except HOST_NAMES: those run on the host through HOST_VIEW, the CPU
backend's loops with the state brought back first (the viscous gauge, at outputs). A case with an option whose loops are not here
yet would be refused when the simulation is built (`refusals`, backends.backend_for; none is,
now).

Where the data live: on the device, from one kernel to the next (device.DeviceMirror). A step
copies nothing but a few numbers (the step's extrema, the outflow check's counts, or the
fluid's bounding box where no drain is, and the masses of the water that leaves; the
non-finite check; at a list build the bounding box of the sort, the tables' largest rows, the
slab starts and the row counts; at the paper model's bed rebuild the highest top and the count
of nodes; at a re-sort of the grains in memory, every 16th list build, its permutation:
host_values). `to_host()` brings the state back for
host code: the set-up's first re-sort, the outputs, checkpoints and failures.
"""
import math

import numpy as np

from ..neighbors import fill_row
from ..sph.drivers import (particle_pressure, particle_rates, particle_viscous_state,
                           wall_particle_state)
from ..sph.checks import particle_leaving
from ..sph.integrators import (correct_particle, predict_particle, verlet_particle,
                               wrap_periodic)
from ..sph.wall_guard import guarded_particle
from ..state import FLUID
from ..timestep import particle_extrema
from . import cpu as cpu_backend
from .cuda_bed import KERNEL_NAMES as BED_KERNEL_NAMES
from .cuda_bed import BedKernels
from .cuda_coupling import KERNEL_NAMES as COUPLING_KERNEL_NAMES
from .cuda_coupling import CouplingKernels
from .cuda_grains import KERNEL_NAMES, GrainKernels
from .cuda_lists import KERNEL_NAMES as LIST_KERNEL_NAMES
from .cuda_lists import ListKernels
from .cuda_sort import KERNEL_NAMES as SORT_KERNEL_NAMES
from .cuda_sleep import KERNEL_NAMES as SLEEP_KERNEL_NAMES
from .cuda_sleep import SleepKernels
from .cuda_sort import SortKernels
from .device import DeviceMirror, HostLoops, cuda_module, device_body, require_gpu

cuda = cuda_module()


def check_ready() -> None:
    """Refuse a run where no GPU is visible (backends.backend_for calls it)."""
    require_gpu(cuda)


#: the phases of a step this backend runs (backends/cpu.py: fluid, grains, coupling), and those
#: of them whose loops run on the host (the CPU backend's, through HOST_VIEW)
PHASES = frozenset({"fluid", "grains", "coupling"})
HOST_PHASES = frozenset()

#: (key, its value that this backend's loops do not run yet, the loops it would need): none
#: now
NOT_YET = []


def refusals(case) -> list:
    """What a case asks of this backend that it does not run yet, one line each (empty: none):
    the keys of NOT_YET. backends.backend_for refuses such a case by its key."""
    lines = []
    for key, value, loops in NOT_YET:
        section, name = key.split(".")
        if getattr(getattr(case, section), name) == value:
            lines.append(f"{key} = {value!r}: {loops} run only on run.backend = 'cpu' so far")
    return lines


_pressure = device_body(particle_pressure)
_wall = device_body(wall_particle_state)
_viscous = device_body(particle_viscous_state)
_rates = device_body(particle_rates)
_verlet = device_body(verlet_particle)
_predict = device_body(predict_particle)
_correct = device_body(correct_particle)
_wrap = device_body(wrap_periodic)
_extrema = device_body(particle_extrema)
_fill_row = device_body(fill_row)
_guarded = device_body(guarded_particle)
_leaving = device_body(particle_leaving)

#: the interface names that run on the host here (HOST_VIEW, below)
HOST_NAMES = ["viscous_parts"]
#: the interface names this backend implements (backends/cpu.py documents them)
__all__ = ["fluid_pressure", "wall_state", "strain_rate_and_viscosity", "fluid_rates",
           "integrate_fluid", "symplectic_predict", "symplectic_correct", "fluid_extrema",
           "fill_neighbor_table", "move_body", "fluid_bounds", "first_non_finite",
           "add_acceleration", "keep_fluid_out_of_walls", "to_host", "host_values", "empty",
           "mark_leaving", "leaving_mass"] + (
               KERNEL_NAMES + COUPLING_KERNEL_NAMES + SORT_KERNEL_NAMES + LIST_KERNEL_NAMES
               + SLEEP_KERNEL_NAMES + BED_KERNEL_NAMES + HOST_NAMES)

#: the device copies of the state, kept between calls
MIRROR = DeviceMirror(cuda)
#: the loops of HOST_PHASES (none) and of HOST_NAMES: every CPU loop, run on the host's arrays
#: (device.HostLoops)
HOST_VIEW = HostLoops(MIRROR, cpu_backend)
# the name with no kernel, run on the host through HOST_VIEW: the viscous gauge (at outputs)
viscous_parts = HOST_VIEW.viscous_parts
# the sleeping grains' checks (dem.sleeping = "at-rest", dem/sleep.AtRest, every
# dem.sleep_check_every drifts) and their wakes, on the same device copies
_SLEEP = SleepKernels(MIRROR)
mark_resting = _SLEEP.mark_resting
add_contact_loads = _SLEEP.add_contact_loads
sleep_decide = _SLEEP.sleep_decide
freeze_tallies = _SLEEP.freeze_tallies
wake_marked = _SLEEP.wake_marked

# the grains' kernels, on the same device copies
_GRAINS = GrainKernels(MIRROR)
grain_body_forces = _GRAINS.grain_body_forces
grain_clear_forces = _GRAINS.grain_clear_forces
add_grain_contacts = _GRAINS.add_grain_contacts
add_force_parts = _GRAINS.add_force_parts
bond_forces = _GRAINS.bond_forces
wall_contact_forces = _GRAINS.wall_contact_forces
grain_first_half = _GRAINS.grain_first_half
grain_second_half = _GRAINS.grain_second_half
first_outside = _GRAINS.first_outside
first_moving = _GRAINS.first_moving
wake_by_neighbours = _GRAINS.wake_by_neighbours

# the cell sort and the re-sort of a neighbour rebuild, on the same device copies
_SORT = SortKernels(MIRROR)
cell_sort = _SORT.cell_sort
take_rows = _SORT.take_rows
take = _SORT.take
nonzero_rows = _SORT.nonzero_rows
mark_rows = _SORT.mark_rows
number_rows = _SORT.number_rows

# the grains' list builds, on the same device copies
_LISTS = ListKernels(MIRROR)
slab_layout = _LISTS.slab_layout
keep_half = _LISTS.keep_half
partner_ids = _LISTS.partner_ids
transfer_history = _LISTS.transfer_history
count_near_walls = _LISTS.count_near_walls
carry_wall_springs = _LISTS.carry_wall_springs
slab_rows = _LISTS.slab_rows

# the coupling's kernels, on the same device copies
_COUPLING = CouplingKernels(MIRROR)
fluid_velocity_laplacian = _COUPLING.fluid_velocity_laplacian
grain_fluid_fields = _COUPLING.grain_fluid_fields
grain_fluid_forces = _COUPLING.grain_fluid_forces
spread_reaction = _COUPLING.spread_reaction
fluid_porosity = _COUPLING.fluid_porosity
grain_volume_near_fluid = _COUPLING.grain_volume_near_fluid
suspended_fraction_field = _COUPLING.suspended_fraction_field
mobilised_grains = _COUPLING.mobilised_grains
exposed_grains = _COUPLING.exposed_grains
returning_grains = _COUPLING.returning_grains
shift_external_force = _COUPLING.shift_external_force
set_rows = _COUPLING.set_rows
grains_near_fluid = _COUPLING.grains_near_fluid
grain_solid_sums = _COUPLING.grain_solid_sums
lattice_grain_sums = _COUPLING.lattice_grain_sums
grains_at_rest = _COUPLING.grains_at_rest

# the paper model's bed boundary and the particles' rebuild, on the same device copies
_BED = BedKernels(MIRROR)
slow_grains = _BED.slow_grains
column_tops = _BED.column_tops
hold_columns = _BED.hold_columns
highest_top = _BED.highest_top
mark_fluid_cells = _BED.mark_fluid_cells
bed_node_flags = _BED.bed_node_flags
bed_nodes = _BED.bed_nodes
flag_values = _BED.flag_values
stack_rows = _BED.stack_rows
full = _BED.full


# ---- kernels: thread i runs particle i's body and stores what it returns -------------------
@cuda.jit
def _pressure_kernel(fluid, prm):
    i = cuda.grid(1)
    if i < fluid.kind.shape[0] and fluid.kind[i] == FLUID:
        fluid.pressure[i] = _pressure(i, fluid, prm)


@cuda.jit
def _wall_kernel(fluid, pairs, box, wall_acc, prm):
    w = cuda.grid(1)
    if w < fluid.kind.shape[0] and fluid.kind[w] != FLUID:
        p_w, rho_w, gx, gy, gz = _wall(w, fluid, pairs, box, wall_acc, prm)
        fluid.pressure[w] = p_w
        fluid.rho[w] = rho_w
        fluid.ghost_vel[w, 0] = gx
        fluid.ghost_vel[w, 1] = gy
        fluid.ghost_vel[w, 2] = gz


@cuda.jit
def _viscous_kernel(fluid, pairs, box, prm, rhe):
    i = cuda.grid(1)
    if i < fluid.kind.shape[0]:
        (rate, mu, sxx, syy, szz, sxy, sxz, syz, wxy, wxz,
         wyz) = _viscous(i, fluid, pairs, box, prm, rhe)
        fluid.shear_rate[i] = rate
        fluid.viscosity[i] = mu
        stress = fluid.stress
        stress[i, 0] = sxx
        stress[i, 1] = syy
        stress[i, 2] = szz
        stress[i, 3] = sxy
        stress[i, 4] = sxz
        stress[i, 5] = syz
        fluid.spin[i, 0] = wxy
        fluid.spin[i, 1] = wxz
        fluid.spin[i, 2] = wyz


@cuda.jit
def _rates_kernel(fluid, pairs, box, prm):
    i = cuda.grid(1)
    if i < fluid.kind.shape[0] and fluid.kind[i] == FLUID:
        dr, ax, ay, az, pax, pay, paz = _rates(i, fluid, pairs, box, prm)
        fluid.drho[i] = dr
        fluid.acc[i, 0] = ax
        fluid.acc[i, 1] = ay
        fluid.acc[i, 2] = az
        fluid.pressure_acc[i, 0] = pax
        fluid.pressure_acc[i, 1] = pay
        fluid.pressure_acc[i, 2] = paz


@cuda.jit(device=True)
def _store_motion(fluid, i, x0, x1, x2, v0, v1, v2, lo, box):
    """Store particle i's new position (wrapped on periodic axes) and velocity."""
    fluid.pos[i, 0] = _wrap(x0, lo[0], box[0])
    fluid.pos[i, 1] = _wrap(x1, lo[1], box[1])
    fluid.pos[i, 2] = _wrap(x2, lo[2], box[2])
    fluid.vel[i, 0] = v0
    fluid.vel[i, 1] = v1
    fluid.vel[i, 2] = v2


@cuda.jit
def _verlet_kernel(fluid, previous, dt, euler, lo, box):
    i = cuda.grid(1)
    if i < fluid.kind.shape[0] and fluid.kind[i] == FLUID:
        rho_new, x0, x1, x2, v0, v1, v2 = _verlet(i, fluid, previous, dt, euler)
        previous.rho[i] = fluid.rho[i]
        fluid.rho[i] = rho_new
        for d in range(3):
            previous.vel[i, d] = fluid.vel[i, d]
        _store_motion(fluid, i, x0, x1, x2, v0, v1, v2, lo, box)


@cuda.jit
def _predict_kernel(fluid, start, dt, lo, box):
    i = cuda.grid(1)
    if i < fluid.kind.shape[0] and fluid.kind[i] == FLUID:
        rho_half, x0, x1, x2, v0, v1, v2 = _predict(i, fluid, dt)
        start.rho[i] = fluid.rho[i]
        fluid.rho[i] = rho_half
        for d in range(3):
            start.pos[i, d] = fluid.pos[i, d]
            start.vel[i, d] = fluid.vel[i, d]
        _store_motion(fluid, i, x0, x1, x2, v0, v1, v2, lo, box)


@cuda.jit
def _correct_kernel(fluid, start, dt, lo, box):
    i = cuda.grid(1)
    if i < fluid.kind.shape[0] and fluid.kind[i] == FLUID:
        rho_new, x0, x1, x2, v0, v1, v2 = _correct(i, fluid, start, dt)
        fluid.rho[i] = rho_new
        _store_motion(fluid, i, x0, x1, x2, v0, v1, v2, lo, box)


@cuda.jit
def _extrema_kernel(acc, vel, viscosity, rho, kind, largest):
    """largest[0:3] = max |a|, |v|, nu; largest[3] = 1 where one of them is not finite (an
    atomic max would pass a NaN over)."""
    i = cuda.grid(1)
    if i < kind.shape[0] and kind[i] == FLUID:
        a_i, v_i, nu_i = _extrema(i, acc, vel, viscosity, rho)
        if not (math.isfinite(a_i) and math.isfinite(v_i)):
            largest[3] = 1.0
        cuda.atomic.max(largest, 0, a_i)
        cuda.atomic.max(largest, 1, v_i)
        cuda.atomic.max(largest, 2, nu_i)


@cuda.jit
def _fill_kernel(query_pos, target_pos, cells, cutoff2, exclude_self, pairs, largest):
    i = cuda.grid(1)
    if i < query_pos.shape[0]:
        found = _fill_row(i, query_pos, target_pos, cells, cells.box_length, cutoff2,
                          exclude_self, pairs.table)
        pairs.counts[i] = found
        cuda.atomic.max(largest, 0, found)


@cuda.jit
def _move_body_kernel(pos, vel, pos_ref, body, which, offset, velocity):
    i = cuda.grid(1)
    if i < pos.shape[0] and body[i] == which:
        for d in range(3):
            pos[i, d] = pos_ref[i, d] + offset[d]
            vel[i, d] = velocity[d]


@cuda.jit
def _bounds_kernel(pos, kind, bounds):
    """bounds[0:3] = -min, bounds[3:6] = max of the fluid's coordinates (one atomic max)."""
    i = cuda.grid(1)
    if i < pos.shape[0] and kind[i] == FLUID:
        for d in range(3):
            cuda.atomic.max(bounds, d, -pos[i, d])
            cuda.atomic.max(bounds, 3 + d, pos[i, d])


@cuda.jit
def _add_acceleration_kernel(acc, extra):
    i = cuda.grid(1)
    if i < acc.shape[0]:
        for d in range(3):
            acc[i, d] += extra[i, d]


@cuda.jit
def _guard_kernel(fluid, walls, solid, allowance, depth, corrected, count):
    i = cuda.grid(1)
    if i < fluid.kind.shape[0]:
        corrected[i] = 0
        if fluid.kind[i] != FLUID:
            return
        moved, x0, x1, x2, v0, v1, v2 = _guarded(i, fluid, walls, solid, allowance, depth)
        if moved:
            corrected[i] = 1
            fluid.pos[i, 0] = x0
            fluid.pos[i, 1] = x1
            fluid.pos[i, 2] = x2
            fluid.vel[i, 0] = v0
            fluid.vel[i, 1] = v1
            fluid.vel[i, 2] = v2
            cuda.atomic.add(count, 0, 1)


@cuda.jit
def _non_finite_kernel(pos, vel, first):
    i = cuda.grid(1)
    if i < pos.shape[0]:
        for d in range(3):
            if not (math.isfinite(pos[i, d]) and math.isfinite(vel[i, d])):
                cuda.atomic.min(first, 0, i)


@cuda.jit
def _leaving_kernel(pos, kind, check, codes, counts):
    i = cuda.grid(1)
    if i < pos.shape[0]:
        code = _leaving(i, pos, kind, check)
        codes[i] = code
        cuda.atomic.add(counts, code, 1)


@cuda.jit
def _leaving_mass_kernel(codes, mass, code, total):
    i = cuda.grid(1)
    if i < codes.shape[0] and codes[i] == code:
        cuda.atomic.add(total, 0, mass[i])


# ---- the interface --------------------------------------------------------------------------
def _n(fluid) -> int:
    return fluid.kind.shape[0]


def to_host() -> None:
    """Copy back what the kernels wrote; the next kernel copies the host's arrays anew."""
    MIRROR.to_host()


def host_values(array):
    """The array with its device copy's values, where a kernel wrote it (that copy kept)."""
    return MIRROR.host_values(array)


def empty(shape, dtype):
    """A new host array whose copy is made in device memory (the kernels fill it; to_host()
    fills the host's), so that it never goes host to device."""
    return MIRROR.adopt(np.empty(shape, dtype=dtype), cuda.device_array(shape, dtype=dtype))


def fluid_pressure(fluid, prm):
    MIRROR.run(_pressure_kernel, _n(fluid), (fluid, prm), (fluid.pressure,))


def wall_state(fluid, pairs, box, wall_acc, prm):
    MIRROR.run(_wall_kernel, _n(fluid), (fluid, pairs, box, wall_acc, prm),
               (fluid.pressure, fluid.rho, fluid.ghost_vel))


def strain_rate_and_viscosity(fluid, pairs, box, prm, rhe):
    MIRROR.run(_viscous_kernel, _n(fluid), (fluid, pairs, box, prm, rhe),
               (fluid.shear_rate, fluid.viscosity, fluid.stress, fluid.spin))


def fluid_rates(fluid, pairs, box, prm):
    MIRROR.run(_rates_kernel, _n(fluid), (fluid, pairs, box, prm),
               (fluid.drho, fluid.acc, fluid.pressure_acc))


def integrate_fluid(fluid, previous, dt, euler, lo, box):
    MIRROR.run(_verlet_kernel, _n(fluid), (fluid, previous, dt, euler, lo, box),
               (fluid.pos, fluid.vel, fluid.rho, previous.vel, previous.rho))


def symplectic_predict(fluid, start, dt, lo, box):
    MIRROR.run(_predict_kernel, _n(fluid), (fluid, start, dt, lo, box),
               (fluid.pos, fluid.vel, fluid.rho, start.pos, start.vel, start.rho))


def symplectic_correct(fluid, start, dt, lo, box):
    MIRROR.run(_correct_kernel, _n(fluid), (fluid, start, dt, lo, box),
               (fluid.pos, fluid.vel, fluid.rho))


def add_acceleration(acc, extra):
    MIRROR.run(_add_acceleration_kernel, acc.shape[0], (acc, extra), (acc,))


def move_body(pos, vel, pos_ref, body, which, offset, velocity):
    MIRROR.run(_move_body_kernel, pos.shape[0], (pos, vel, pos_ref, body, which, offset, velocity),
               (pos, vel))


def fluid_extrema(acc, vel, viscosity, rho, kind):
    largest = MIRROR.reduced(_extrema_kernel, kind.shape[0], (acc, vel, viscosity, rho, kind),
                             np.zeros(4))
    if largest[3] > 0.0:
        return math.nan, math.nan, float(largest[2])
    return float(largest[0]), float(largest[1]), float(largest[2])


def fluid_bounds(pos, kind, lo, hi):
    bounds = MIRROR.reduced(_bounds_kernel, pos.shape[0], (pos, kind), np.full(6, -math.inf))
    lo[:] = -bounds[:3]
    hi[:] = bounds[3:]


def keep_fluid_out_of_walls(fluid, walls, solid, allowance, depth, corrected) -> int:
    # the walls move on the host (dem/walls.py): their few numbers go down at every call
    count = MIRROR.reduced(_guard_kernel, _n(fluid),
                           (fluid, MIRROR.fresh(walls), MIRROR.fresh(solid), allowance, depth,
                            corrected), np.zeros(1, dtype=np.int64))
    MIRROR.wrote(fluid.pos, fluid.vel, corrected)
    return int(count[0])


def mark_leaving(pos, kind, check, codes) -> tuple:
    """sph/checks.mark_leaving: the four counts are what comes back."""
    counts = MIRROR.reduced(_leaving_kernel, pos.shape[0], (pos, kind, check, codes),
                            np.zeros(4, dtype=np.int64))
    MIRROR.wrote(codes)
    return tuple(int(c) for c in counts)


def leaving_mass(codes, mass, code) -> float:
    """sph/checks.leaving_mass, summed with atomics (in no fixed order: to rounding)."""
    return float(MIRROR.reduced(_leaving_mass_kernel, codes.shape[0], (codes, mass, code),
                                np.zeros(1))[0])


def first_non_finite(pos, vel) -> int:
    return MIRROR.first_index(_non_finite_kernel, pos.shape[0], (pos, vel))


def fill_neighbor_table(query_pos, target_pos, cells, cutoff, exclude_self, pairs):
    largest = MIRROR.reduced(_fill_kernel, query_pos.shape[0],
                             (query_pos, target_pos, cells, cutoff * cutoff, exclude_self, pairs),
                             np.zeros(1, dtype=np.int32))
    MIRROR.wrote(pairs.table, pairs.counts)
    return int(largest[0])
