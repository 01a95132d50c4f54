"""The coupling on the CUDA backend: one GPU thread per grain with fluid in reach (the rows of
the grain->fluid table) or per SPH particle, over the CPU loops' bodies and laws
(coupling/drivers.py: grain_fields_at, grain_force_at, grain_reaction, particle_porosity and
the rest; backends/device.py says how they are reused).

What differs from the CPU loops: the scatters from the grains onto the fluid (the reaction, the
grains' volume for eps and for alpha_s) add with atomics, where the CPU adds fixed chunks of
grains in their order, so those sums match the CPU's to rounding, not bit for bit. The fields,
the forces, the Laplacian, eps and alpha_s at a particle given those sums, and the grain marks
are the CPU's own bodies.

The paper model's bed boundary (`Coupler.regenerate_bed`, at each fluid list rebuild) has its
kernels in backends/cuda_bed.py; the bed rule's resting marks are here. The paper model's grain
sums (Eq. 30) are
kernels, over pairs and through a lattice (`coupling.porosity_sum`): the lattice's spread adds
with atomics, so its sums match the CPU's serial spread to rounding.
"""
import math

import numpy as np
from numba import float64

from ..coupling.drivers import (fields_switches, grain_fields_at, grain_force_at,
                                grain_mobilised_at, grain_reaction, grain_returns_force,
                                grain_solid_sum,
                                particle_porosity, particle_suspended_fraction,
                                particle_velocity_laplacian, reaction_share, row_has_fluid,
                                solid_share, store_fields, store_grain_force, wall_porosity)
from ..coupling.laws import grain_at_rest
from ..coupling.porosity_lattice import (corner_share, lattice_cell, lattice_grain_sum,
                                         lattice_setup, node_of, smoothed_node)
from ..state import FLUID, FREE_GRAIN
from .cuda_sort import point_bounds
from .device import DeviceMirror, cuda_module, device_body

cuda = cuda_module()

_switches = device_body(fields_switches)
_fields = device_body(grain_fields_at)
_force = device_body(grain_force_at)
_store_fields = device_body(store_fields)
_store_force = device_body(store_grain_force)
_reaction = device_body(grain_reaction)
_share = device_body(reaction_share)
_solid_share = device_body(solid_share)
_porosity = device_body(particle_porosity)
_wall_porosity = device_body(wall_porosity)
_laplacian = device_body(particle_velocity_laplacian)
_suspended = device_body(particle_suspended_fraction)
_mobilised = device_body(grain_mobilised_at)
_returns_force = device_body(grain_returns_force)
_row_has_fluid = device_body(row_has_fluid)
_solid_sum = device_body(grain_solid_sum)
_at_rest = device_body(grain_at_rest)
_lattice_cell = device_body(lattice_cell)
_corner_share = device_body(corner_share)
_node_of = device_body(node_of)
_smoothed_node = device_body(smoothed_node)
_lattice_sum = device_body(lattice_grain_sum)

#: the coupling's names of the interface that run kernels (backends/cpu.py documents them)
KERNEL_NAMES = ["fluid_velocity_laplacian", "grain_fluid_fields", "grain_fluid_forces",
                "spread_reaction", "fluid_porosity", "grain_volume_near_fluid",
                "suspended_fraction_field", "mobilised_grains", "exposed_grains",
                "returning_grains", "shift_external_force", "set_rows", "grains_near_fluid",
                "grain_solid_sums", "lattice_grain_sums", "grains_at_rest"]
#: the fit's normal equations of one grain (grain_fields_at: 4 x 4 and 4)
FIT_SIZE = 4


# ---- kernels ---------------------------------------------------------------------------------
@cuda.jit
def _clear_rows_kernel(values):
    """values[i, :] = 0 (a 2D array) for every row i."""
    i = cuda.grid(1)
    if i < values.shape[0]:
        for a in range(values.shape[1]):
            values[i, a] = 0.0


@cuda.jit
def _laplacian_kernel(fluid, pairs, box, prm, laplacian):
    i = cuda.grid(1)
    if i < fluid.kind.shape[0]:
        lx = ly = lz = 0.0
        if fluid.kind[i] == FLUID:
            lx, ly, lz = _laplacian(i, fluid, pairs, box, prm)
        laplacian[i, 0] = lx
        laplacian[i, 1] = ly
        laplacian[i, 2] = lz


@cuda.jit
def _fields_kernel(active, gpos, fluid, flaplacian, pairs, box, prm, cprm, fields):
    n = cuda.grid(1)
    if n < active.shape[0]:
        a = cuda.local.array((FIT_SIZE, FIT_SIZE), float64)
        b = cuda.local.array(FIT_SIZE, float64)
        _store_fields(n, fields, _fields(n, active[n], gpos, fluid, flaplacian, pairs, box, prm,
                                         cprm, _switches(cprm), fields.pair_weight, (a, b)))


@cuda.jit
def _forces_kernel(active, grains, gvolume, fields, grain_sum, cprm, out, shortest):
    n = cuda.grid(1)
    if n < active.shape[0]:
        k = active[n]
        eps, slip, fx, fy, fz, bx, by, bz, relaxation = _force(n, k, grains, gvolume, fields,
                                                               grain_sum, cprm, cprm.drag)
        _store_force(k, out, eps, slip, fx, fy, fz, bx, by, bz)
        cuda.atomic.min(shortest, 0, relaxation)


@cuda.jit
def _reaction_kernel(active, force, gvolume, returns, frho, pairs, fields, prm, cprm,
                     fluid_acc):
    """Row n's grain hands its force to its fluid neighbours (fluid_acc cleared before)."""
    n = cuda.grid(1)
    if n < active.shape[0]:
        sends, fx, fy, fz = _reaction(n, active[n], force, gvolume, returns, fields, prm, cprm)
        if not sends:
            return
        for m in range(pairs.counts[n]):
            wk = fields.pair_weight[n, m]
            if wk == 0.0:  # a boundary particle, or beyond 2h
                continue
            i = pairs.table[n, m]
            share = _share(wk, frho[i], fields.fluid_sum[n], cprm)
            cuda.atomic.add(fluid_acc, (i, 0), fx * share)
            cuda.atomic.add(fluid_acc, (i, 1), fy * share)
            cuda.atomic.add(fluid_acc, (i, 2), fz * share)


@cuda.jit
def _solid_kernel(active, gpos, fluid_side_volume, fpos, grain_pairs, box, prm, solid):
    """Row n's grain adds its volume to the support of each fluid neighbour (solid cleared)."""
    n = cuda.grid(1)
    if n < active.shape[0]:
        k = active[n]
        for m in range(grain_pairs.counts[n]):
            i = grain_pairs.table[n, m]
            cuda.atomic.add(solid, (i, 0),
                            _solid_share(fpos, i, gpos, k, box, prm, fluid_side_volume))


@cuda.jit
def _fluid_porosity_kernel(solid, fluid, pairs, box, prm, cprm):
    i = cuda.grid(1)
    if i < fluid.kind.shape[0] and fluid.kind[i] == FLUID:
        fluid.porosity[i] = _porosity(i, solid[i, 0], fluid, pairs, box, prm, cprm, cprm.dim)


@cuda.jit
def _wall_porosity_kernel(fluid, pairs, box, prm):
    """After the fluid's eps (a launch of its own: every fluid eps is final here)."""
    w = cuda.grid(1)
    if w < fluid.kind.shape[0] and fluid.kind[w] != FLUID:
        fluid.porosity[w] = _wall_porosity(w, fluid, pairs, box, prm)


@cuda.jit
def _volume_near_kernel(active, fluid_side_volume, mobilised, pairs, fields, volumes):
    """volumes[i] = (all, mobilised) grain volume within 2h of fluid particle i (cleared)."""
    n = cuda.grid(1)
    if n < active.shape[0]:
        k = active[n]
        for m in range(pairs.counts[n]):
            if fields.pair_weight[n, m] == 0.0:  # a boundary particle, or beyond 2h
                continue
            i = pairs.table[n, m]
            cuda.atomic.add(volumes, (i, 0), fluid_side_volume[k])
            if mobilised[k]:
                cuda.atomic.add(volumes, (i, 1), fluid_side_volume[k])


@cuda.jit
def _split_volumes_kernel(volumes, all_volume, mobilised_volume):
    i = cuda.grid(1)
    if i < volumes.shape[0]:
        all_volume[i] = volumes[i, 0]
        mobilised_volume[i] = volumes[i, 1]


@cuda.jit
def _suspended_kernel(fluid, pairs, box, prm, grain_volume, mobilised_volume, alpha):
    i = cuda.grid(1)
    if i < fluid.kind.shape[0]:
        alpha[i] = 0.0
        if fluid.kind[i] == FLUID:
            alpha[i] = _suspended(i, fluid, pairs, box, prm, grain_volume, mobilised_volume)


@cuda.jit
def _mobilised_kernel(exposed, kind, contact_count, sliding_count, vel, rule, mobilised_speed,
                      mobilised):
    k = cuda.grid(1)
    if k < kind.shape[0]:
        mobilised[k] = _mobilised(k, exposed, kind, contact_count, sliding_count, vel, rule,
                                  mobilised_speed)


@cuda.jit
def _near_fluid_kernel(table, counts, fkind, near):
    k = cuda.grid(1)
    if k < counts.shape[0]:
        near[k] = _row_has_fluid(k, table, counts, fkind)


@cuda.jit
def _solid_sums_kernel(gpos, fluid_side_volume, needed, cells, prm, grain_sum):
    k = cuda.grid(1)
    if k < gpos.shape[0]:
        grain_sum[k] = _solid_sum(k, gpos, fluid_side_volume, cells, prm) if needed[k] else 0.0


@cuda.jit
def _at_rest_kernel(kind, contact_count, sliding_count, at_rest):
    k = cuda.grid(1)
    if k < kind.shape[0]:
        at_rest[k] = _at_rest(kind[k] == FREE_GRAIN, contact_count[k], sliding_count[k])


@cuda.jit
def _clear_lattice_kernel(lattice, read):
    flat = cuda.grid(1)
    if flat < lattice.size:
        mx, my, mz = _node_of(flat, lattice.shape)
        lattice[mx, my, mz] = 0.0
        read[mx, my, mz] = False


@cuda.jit
def _spread_kernel(gpos, volume, needed, nodes, lattice, read):
    """M_n += w_kn V_k of grain k (atomic: grains share nodes), and the nodes a needed grain
    reads back marked (porosity_lattice.spread_volumes and mark_read_nodes)."""
    k = cuda.grid(1)
    if k < gpos.shape[0]:
        cell = _lattice_cell(k, gpos, nodes)
        for corner in range(8):
            nx, ny, nz, w = _corner_share(corner, cell, nodes)
            if nx >= 0:
                cuda.atomic.add(lattice, (nx, ny, nz), w * volume[k])
                if needed[k]:
                    read[nx, ny, nz] = True


@cuda.jit
def _smooth_kernel(lattice, stencil, reach, shape, wrap, read, smoothed):
    flat = cuda.grid(1)
    if flat < lattice.size:
        mx, my, mz = _node_of(flat, shape)
        smoothed[mx, my, mz] = _smoothed_node(mx, my, mz, lattice, stencil, reach, shape,
                                              wrap) if read[mx, my, mz] else 0.0


@cuda.jit
def _lattice_sums_kernel(gpos, volume, needed, nodes, stencil, reach, smoothed, grain_sum):
    k = cuda.grid(1)
    if k < gpos.shape[0]:
        grain_sum[k] = _lattice_sum(k, gpos, volume, nodes, stencil, reach, smoothed) \
            if needed[k] else 0.0


@cuda.jit
def _clear_marks_kernel(marks):
    k = cuda.grid(1)
    if k < marks.shape[0]:
        marks[k] = False


@cuda.jit
def _exposed_kernel(active, fluid_neighbours, exposed):
    n = cuda.grid(1)
    if n < active.shape[0]:
        exposed[active[n]] = fluid_neighbours[n] > 0


@cuda.jit
def _returns_kernel(active, exposed, kind, gpos, surface, returns):
    n = cuda.grid(1)
    if n < active.shape[0]:
        k = active[n]
        returns[k] = _returns_force(k, exposed, kind, gpos, surface)


@cuda.jit
def _shift_kernel(force, old_external, new_external):
    k = cuda.grid(1)
    if k < force.shape[0]:
        for a in range(3):
            force[k, a] += new_external[k, a] - old_external[k, a]


@cuda.jit
def _set_rows_kernel(target, source):
    k = cuda.grid(1)
    if k < target.shape[0]:
        for a in range(target.shape[1]):
            target[k, a] = source[k, a]


# ---- the interface ---------------------------------------------------------------------------
class CouplingKernels:
    """The coupling's interface names (backends/cpu.py) as kernels on the device copies of
    `mirror`; the sums the scatters add into are device scratch kept per size."""

    def __init__(self, mirror: DeviceMirror):
        self.mirror = mirror
        self.scratch = {}  # (name, rows, columns) -> a host array whose device copy is the sum

    def _sum(self, name: str, rows: int, columns: int) -> np.ndarray:
        """The host stand-in of a device sum, cleared on the device by each use; its host
        values are never read (the kernels do not mark it written)."""
        key = (name, rows, columns)
        if key not in self.scratch:
            self.scratch = {k: v for k, v in self.scratch.items() if k[0] != name}
            self.scratch[key] = np.zeros((rows, columns))
        values = self.scratch[key]
        self.mirror.run(_clear_rows_kernel, rows, (values,))
        return values

    def fluid_velocity_laplacian(self, fluid, pairs, box, prm, laplacian):
        self.mirror.run(_laplacian_kernel, fluid.kind.shape[0], (fluid, pairs, box, prm,
                                                                 laplacian), (laplacian,))

    def grain_fluid_fields(self, active, gpos, fluid, flaplacian, pairs, box, prm, cprm,
                           fields, scratch):
        """As the CPU's; `scratch` (the CPU's per-thread fit rows) is not used: each thread
        holds its fit in local memory."""
        self.mirror.run(_fields_kernel, active.shape[0],
                        (active, gpos, fluid, flaplacian, pairs, box, prm, cprm, fields),
                        tuple(fields))

    def grain_fluid_forces(self, active, grains, gvolume, fields, grain_sum, cprm, out):
        shortest = self.mirror.reduced(_forces_kernel, active.shape[0],
                                       (active, grains, gvolume, fields, grain_sum, cprm, out),
                                       np.array([math.inf]))
        self.mirror.wrote(*out)
        return float(shortest[0])

    def spread_reaction(self, active, force, gvolume, returns, fluid, pairs, fields, prm, cprm,
                        fluid_acc):
        self.mirror.run(_clear_rows_kernel, fluid_acc.shape[0], (fluid_acc,))
        self.mirror.run(_reaction_kernel, active.shape[0],
                        (active, force, gvolume, returns, fluid.rho, pairs, fields, prm, cprm,
                         fluid_acc), (fluid_acc,))

    def fluid_porosity(self, active, gpos, fluid_side_volume, fluid, grain_pairs, fluid_pairs,
                       box, prm, cprm):
        n_sph = fluid.kind.shape[0]
        solid = self._sum("solid", n_sph, 1)
        self.mirror.run(_solid_kernel, active.shape[0],
                        (active, gpos, fluid_side_volume, fluid.pos, grain_pairs, box, prm,
                         solid))
        self.mirror.run(_fluid_porosity_kernel, n_sph, (solid, fluid, fluid_pairs, box, prm,
                                                        cprm), (fluid.porosity,))
        self.mirror.run(_wall_porosity_kernel, n_sph, (fluid, fluid_pairs, box, prm))

    def grain_volume_near_fluid(self, active, fluid_side_volume, mobilised, pairs, fields,
                                all_volume, mobilised_volume):
        volumes = self._sum("volumes", all_volume.shape[0], 2)
        self.mirror.run(_volume_near_kernel, active.shape[0],
                        (active, fluid_side_volume, mobilised, pairs, fields, volumes))
        self.mirror.run(_split_volumes_kernel, all_volume.shape[0],
                        (volumes, all_volume, mobilised_volume), (all_volume, mobilised_volume))

    def suspended_fraction_field(self, fluid, pairs, box, prm, grain_volume, mobilised_volume,
                                 alpha):
        self.mirror.run(_suspended_kernel, fluid.kind.shape[0],
                        (fluid, pairs, box, prm, grain_volume, mobilised_volume, alpha),
                        (alpha,))

    def mobilised_grains(self, exposed, kind, contact_count, sliding_count, vel, rule,
                         mobilised_speed, mobilised):
        self.mirror.run(_mobilised_kernel, kind.shape[0],
                        (exposed, kind, contact_count, sliding_count, vel, rule,
                         mobilised_speed, mobilised), (mobilised,))

    def grains_near_fluid(self, table, counts, fkind):
        """coupling/drivers.grains_near_fluid on the device: the marks are a new host array
        whose device copy holds them."""
        near = self.mirror.adopt(np.empty(counts.shape[0], dtype=np.bool_),
                                 cuda.device_array(counts.shape[0], dtype=np.bool_))
        if counts.shape[0]:
            self.mirror.run(_near_fluid_kernel, counts.shape[0], (table, counts, fkind, near))
        return near

    def grain_solid_sums(self, gpos, fluid_side_volume, needed, cells, prm, grain_sum):
        self.mirror.run(_solid_sums_kernel, gpos.shape[0],
                        (gpos, fluid_side_volume, needed, cells, prm, grain_sum), (grain_sum,))

    def lattice_grain_sums(self, gpos, volume, needed, spacing, prm, domain, grain_sum):
        """porosity_lattice.lattice_grain_sums on the device: the lattice's geometry and kernel
        stencil from the grains' bounds (six numbers back), its three fields in device
        memory."""
        n = gpos.shape[0]
        if n == 0:
            return
        lo, hi = point_bounds(self.mirror.device(gpos))
        grid, stencil, reach = lattice_setup(lo, hi, spacing, prm, domain)
        shape = tuple(int(m) for m in grid.shape)
        nodes = self.mirror.fresh(grid.nodes())
        lattice = cuda.device_array(shape)
        read = cuda.device_array(shape, dtype=np.bool_)
        smoothed = cuda.device_array(shape)
        stencil, reach = cuda.to_device(stencil), cuda.to_device(reach)
        size = int(np.prod(shape))
        self.mirror.run(_clear_lattice_kernel, size, (lattice, read))
        self.mirror.run(_spread_kernel, n, (gpos, volume, needed, nodes, lattice, read))
        self.mirror.run(_smooth_kernel, size,
                        (lattice, stencil, reach, nodes.shape, nodes.wrap, read, smoothed))
        self.mirror.run(_lattice_sums_kernel, n,
                        (gpos, volume, needed, nodes, stencil, reach, smoothed, grain_sum),
                        (grain_sum,))

    def grains_at_rest(self, kind, contact_count, sliding_count, at_rest):
        self.mirror.run(_at_rest_kernel, kind.shape[0],
                        (kind, contact_count, sliding_count, at_rest), (at_rest,))

    def exposed_grains(self, active, fluid_neighbours, exposed):
        self.mirror.run(_clear_marks_kernel, exposed.shape[0], (exposed,))
        self.mirror.run(_exposed_kernel, active.shape[0], (active, fluid_neighbours, exposed),
                        (exposed,))

    def returning_grains(self, active, exposed, kind, gpos, surface, returns):
        self.mirror.run(_clear_marks_kernel, returns.shape[0], (returns,))
        self.mirror.run(_returns_kernel, active.shape[0],
                        (active, exposed, kind, gpos, surface, returns), (returns,))

    def shift_external_force(self, force, old_external, new_external):
        self.mirror.run(_shift_kernel, force.shape[0], (force, old_external, new_external),
                        (force,))

    def set_rows(self, target, source):
        self.mirror.run(_set_rows_kernel, target.shape[0], (target, source), (target,))
