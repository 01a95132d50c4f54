"""The grain sums of the porosity through a lattice (`coupling.porosity_sum = "lattice"`).

The pair form sum_{l != k} W_kl V_l visits every grain within 2h of grain k: about 2,000 of
them in a 2D monolayer with h = 14 d50, which made these sums most of a paper-preset flushing
step. Here the grain volumes are spread on a lattice of spacing dx_L = h / cells_per_h with
linear (cloud-in-cell) weights, the lattice field is smoothed with W sampled at the node
offsets, and the result is read back at each grain with the same linear weights:

    S_k = sum_m w_km sum_n W(x_m - x_n) M_n - V_k sum_m sum_n w_km w_kn W(x_m - x_n),
    M_n = sum_l w_ln V_l,

the last term removing the grain's own share, as the pair form leaves the grain out. Each
linear spreading widens the kernel by a variance dx_L^2 / 6 per axis (two of them against the
cubic spline's h^2 / 2 ... 0.3 h^2): the sums are the pair sums, smoothed a little more; in a
uniform packing they agree to the lattice's quadrature error. docs/model.md gives the measured
difference. In 2D the lattice spans x and z (the grains are a monolayer at one y).
"""
import math
from collections import namedtuple

import numpy as np
from numba import njit, prange

from ..sph.kernels import SUPPORT, kernel_value

#: a lattice larger than this many nodes is refused (the pair form is then the cheaper one)
MAX_LATTICE_NODES = 50_000_000
#: the lattice's geometry as one argument of the loops: lower corner, spacing, node counts and
#: periodic flags per axis
LatticeNodes = namedtuple("LatticeNodes", ["origin", "step", "shape", "wrap"])


def point_bounds(pos):
    """(lowest, highest) coordinate of the points along each axis (zeros with no point)."""
    if not len(pos):
        return np.zeros(3), np.zeros(3)
    return pos.min(axis=0), pos.max(axis=0)


class PorosityLattice:
    """Lattice geometry for one call: origin, spacing, node counts and periodic flags per axis,
    over grains whose coordinates lie in [lo, hi] (point_bounds)."""

    def __init__(self, lo, hi, spacing, domain):
        dim, domain_lo, domain_hi, periodic = domain.dim, domain.lo, domain.hi, domain.periodic
        origin = np.zeros(3)
        shape = np.ones(3, dtype=np.int64)
        step = np.full(3, float(spacing))
        wrap = np.zeros(3, dtype=np.bool_)
        for axis in range(3):
            if dim == 2 and axis == 1:
                origin[axis] = lo[1]
                continue
            if periodic[axis]:
                length = domain_hi[axis] - domain_lo[axis]
                shape[axis] = max(1, int(round(length / spacing)))
                step[axis] = length / shape[axis]
                origin[axis] = domain_lo[axis]
                wrap[axis] = True
            else:
                origin[axis] = lo[axis] - spacing
                shape[axis] = int(math.ceil((hi[axis] - lo[axis]) / spacing)) + 3
        nodes = int(np.prod(shape))
        if nodes > MAX_LATTICE_NODES:
            raise ValueError(
                f"coupling.porosity_sum = 'lattice' needs {nodes:,} lattice nodes here (at most "
                f"{MAX_LATTICE_NODES:,}); lower coupling.porosity_lattice_cells or use "
                f"coupling.porosity_sum = 'pairs'")
        self.origin, self.shape, self.step, self.wrap = origin, shape, step, wrap

    def nodes(self) -> LatticeNodes:
        return LatticeNodes(self.origin, self.step, self.shape, self.wrap)


def kernel_stencil(kernel_id, alpha_d, h, step, shape, wrap, dim):
    """W at the node offsets within 2h, normalised so that it sums to 1 / dx_L^d (the lattice's
    own partition of unity). Axes collapsed in 2D get one offset. A periodic axis must hold the
    whole support once: 2 reach + 1 <= nodes along it."""
    reach = np.zeros(3, dtype=np.int64)
    for axis in range(3):
        if not (dim == 2 and axis == 1):
            reach[axis] = int(math.floor(SUPPORT * h / step[axis]))
        if wrap[axis] and 2 * reach[axis] + 1 > shape[axis]:
            raise ValueError(
                f"coupling.porosity_sum = 'lattice': the periodic length along axis {axis} "
                f"({shape[axis] * step[axis]:.4g} m) is shorter than the kernel's support 4h "
                f"({2 * SUPPORT * h:.4g} m); use coupling.porosity_sum = 'pairs'")
    stencil = _sample_kernel(kernel_id, alpha_d, h, step, reach)
    cell_volume = step[0] * step[2] * (step[1] if dim == 3 else 1.0)
    stencil *= 1.0 / (stencil.sum() * cell_volume)
    return stencil, reach


@njit(cache=True)
def _sample_kernel(kernel_id, alpha_d, h, step, reach):
    stencil = np.zeros((2 * reach[0] + 1, 2 * reach[1] + 1, 2 * reach[2] + 1))
    for a in range(-reach[0], reach[0] + 1):
        for b in range(-reach[1], reach[1] + 1):
            for c in range(-reach[2], reach[2] + 1):
                r = math.sqrt((a * step[0]) ** 2 + (b * step[1]) ** 2 + (c * step[2]) ** 2)
                stencil[a + reach[0], b + reach[1], c + reach[2]] = kernel_value(
                    kernel_id, r / h, alpha_d)
    return stencil


@njit(cache=True, inline="always")
def _lower_node(x, origin, step, n, wrap):
    """(lower node index, weight of the upper node) of the linear weights along one axis."""
    if n == 1 and not wrap:
        return 0, 0.0
    f = (x - origin) / step
    i = int(math.floor(f))
    upper = f - i
    if wrap:
        i = i % n
    return i, upper


@njit(cache=True, inline="always")
def _node(i, n, wrap):
    """A node index along one axis, wrapped on a periodic axis; -1 off an open lattice."""
    if wrap:
        return i % n
    if i < 0 or i >= n:
        return -1
    return i


@njit(cache=True, inline="always")
def _corner_weight(corner, ux, uy, uz):
    """The linear weight of corner 0..7 (bits x, y, z: upper node) of a grain's lattice cell."""
    a, b, c = corner & 1, (corner >> 1) & 1, corner >> 2
    return (ux if a else 1.0 - ux) * (uy if b else 1.0 - uy) * (uz if c else 1.0 - uz)


@njit(cache=True, inline="always")
def _corner_node(corner, ix, iy, iz, shape, wrap):
    """The node of corner 0..7 of the cell with lower node (ix, iy, iz); nx = -1 off the lattice."""
    nx = _node(ix + (corner & 1), shape[0], wrap[0])
    ny = _node(iy + ((corner >> 1) & 1), shape[1], wrap[1])
    nz = _node(iz + (corner >> 2), shape[2], wrap[2])
    if ny < 0 or nz < 0:
        nx = -1
    return nx, ny, nz


@njit(cache=True, inline="always")
def lattice_cell(k, gpos, nodes):
    """(ix, iy, iz, ux, uy, uz): the lower node of grain k's lattice cell and the upper nodes'
    linear weights along each axis."""
    origin, step, shape, wrap = nodes.origin, nodes.step, nodes.shape, nodes.wrap
    ix, ux = _lower_node(gpos[k, 0], origin[0], step[0], shape[0], wrap[0])
    iy, uy = _lower_node(gpos[k, 1], origin[1], step[1], shape[1], wrap[1])
    iz, uz = _lower_node(gpos[k, 2], origin[2], step[2], shape[2], wrap[2])
    return ix, iy, iz, ux, uy, uz


@njit(cache=True, inline="always")
def corner_share(corner, cell, nodes):
    """(nx, ny, nz, w): corner 0..7 of a grain's lattice cell (lattice_cell) and its linear
    weight; nx = -1 where the node is off the lattice or its weight is zero. The grain body of
    the spread and of the read marks."""
    ix, iy, iz, ux, uy, uz = cell
    w = _corner_weight(corner, ux, uy, uz)
    nx, ny, nz = _corner_node(corner, ix, iy, iz, nodes.shape, nodes.wrap)
    if w == 0.0:
        nx = -1
    return nx, ny, nz, w


@njit(cache=True)
def spread_volumes(gpos, volume, nodes, lattice):
    """M_n = sum_l w_ln V_l (serial: grains share nodes); nodes: LatticeNodes."""
    lattice[:] = 0.0
    for k in range(gpos.shape[0]):
        cell = lattice_cell(k, gpos, nodes)
        for corner in range(8):
            nx, ny, nz, w = corner_share(corner, cell, nodes)
            if nx >= 0:
                lattice[nx, ny, nz] += w * volume[k]


@njit(cache=True)
def mark_read_nodes(gpos, needed, nodes, read):
    """The nodes that a needed grain reads back from."""
    read[:] = False
    for k in range(gpos.shape[0]):
        if not needed[k]:
            continue
        cell = lattice_cell(k, gpos, nodes)
        for corner in range(8):
            nx, ny, nz, _ = corner_share(corner, cell, nodes)
            if nx >= 0:
                read[nx, ny, nz] = True


@njit(cache=True, inline="always")
def node_of(flat, shape):
    """(mx, my, mz) of node `flat` of the lattice (x fastest)."""
    return flat % shape[0], (flat // shape[0]) % shape[1], flat // (shape[0] * shape[1])


@njit(cache=True, inline="always")
def smoothed_node(mx, my, mz, lattice, stencil, reach, shape, wrap):
    """F_m = sum_n W(x_m - x_n) M_n at node (mx, my, mz): the node body of smooth_lattice."""
    total = 0.0
    for c in range(-reach[2], reach[2] + 1):
        nz = _node(mz + c, shape[2], wrap[2])
        if nz < 0:
            continue
        for b in range(-reach[1], reach[1] + 1):
            ny = _node(my + b, shape[1], wrap[1])
            if ny < 0:
                continue
            for a in range(-reach[0], reach[0] + 1):
                nx = _node(mx + a, shape[0], wrap[0])
                if nx < 0:
                    continue
                total += stencil[a + reach[0], b + reach[1], c + reach[2]] * \
                    lattice[nx, ny, nz]
    return total


@njit(cache=True, parallel=True)
def smooth_lattice(lattice, stencil, reach, shape, wrap, read, smoothed):
    """F_m at the nodes that are read back (smoothed_node; 0 at the others)."""
    for flat in prange(shape[0] * shape[1] * shape[2]):
        mx, my, mz = node_of(flat, shape)
        smoothed[mx, my, mz] = smoothed_node(mx, my, mz, lattice, stencil, reach, shape, wrap) \
            if read[mx, my, mz] else 0.0


@njit(cache=True, inline="always")
def lattice_grain_sum(k, gpos, volume, nodes, stencil, reach, smoothed):
    """S_k from the smoothed field at grain k's nodes, less its own share (module docstring):
    the grain body of read_grain_sums."""
    cell = lattice_cell(k, gpos, nodes)
    ux, uy, uz = cell[3], cell[4], cell[5]
    total = 0.0
    own = 0.0
    for corner in range(8):
        nx, ny, nz, w = corner_share(corner, cell, nodes)
        if nx < 0:
            continue
        total += w * smoothed[nx, ny, nz]
        for other in range(8):
            w2 = _corner_weight(other, ux, uy, uz)
            if w2 == 0.0:
                continue
            own += w * w2 * stencil[(corner & 1) - (other & 1) + reach[0],
                                    ((corner >> 1) & 1) - ((other >> 1) & 1) + reach[1],
                                    (corner >> 2) - (other >> 2) + reach[2]]
    return total - volume[k] * own


@njit(cache=True, parallel=True)
def read_grain_sums(gpos, volume, needed, nodes, stencil, reach, smoothed, grain_sum):
    """lattice_grain_sum of every needed grain (0 for the others)."""
    for k in prange(gpos.shape[0]):
        grain_sum[k] = lattice_grain_sum(k, gpos, volume, nodes, stencil, reach, smoothed) \
            if needed[k] else 0.0


def lattice_setup(lo, hi, spacing, prm, domain):
    """(PorosityLattice, stencil, reach) of one call: the lattice over grains within [lo, hi]
    and the kernel of prm (h, kernel_id, alpha_d: sph/params.SphParams) at its node offsets."""
    grid = PorosityLattice(lo, hi, spacing, domain)
    stencil, reach = kernel_stencil(prm.kernel_id, prm.alpha_d, prm.h, grid.step, grid.shape,
                                    grid.wrap, domain.dim)
    return grid, stencil, reach


def lattice_grain_sums(gpos, volume, needed, spacing, prm, domain, grain_sum):
    """sum_{l != k} W_kl V_l for the grains marked `needed`, through the lattice of this
    spacing, with the kernel of prm (h, kernel_id, alpha_d: sph/params.SphParams) over the
    domain (geometry.Domain)."""
    grid, stencil, reach = lattice_setup(*point_bounds(gpos), spacing, prm, domain)
    shape = tuple(int(n) for n in grid.shape)
    lattice = np.zeros(shape)
    read = np.zeros(shape, dtype=np.bool_)
    smoothed = np.zeros(shape)
    nodes = grid.nodes()
    spread_volumes(gpos, volume, nodes, lattice)
    mark_read_nodes(gpos, needed, nodes, read)
    smooth_lattice(lattice, stencil, reach, grid.shape, grid.wrap, read, smoothed)
    read_grain_sums(gpos, volume, needed, nodes, stencil, reach, smoothed, grain_sum)
