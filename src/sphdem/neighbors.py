"""Neighbour search: a cell list built by counting sort, and Verlet lists with a skin.

Positions are always (N, 3) float64; in 2D the y column is zero and the grid has one cell along y,
so the same compiled code serves 2D and 3D. A periodic axis is marked by a positive entry of
`box_length`; distances along it follow the minimum-image convention.

The neighbour list is a fixed-width table (N, capacity). When a particle has more neighbours than
the capacity, the build reports the largest count and the caller grows the table and builds again:
nothing is ever dropped silently.
"""
import math
from collections import namedtuple
from dataclasses import dataclass

import numpy as np
from numba import njit, prange

from .compiled import PerChoice


@dataclass
class CellGrid:
    """A regular grid of cubic cells covering the particles at build time."""

    origin: np.ndarray  # (3,) lower corner
    cell_size: float
    shape: np.ndarray  # (3,) int64 cells per axis
    box_length: np.ndarray  # (3,) periodic length, 0 on open axes

    @property
    def count(self) -> int:
        return int(np.prod(self.shape))

    def sorted_cells(self, order, cell_start) -> "SortedCells":
        """The grid with a point set sorted on it (cell_sort's order and cell_start), as one
        argument of the loops."""
        return SortedCells(order, cell_start, self.origin, self.cell_size, self.shape,
                           self.box_length)


def make_grid(pos: np.ndarray, cell_size: float, domain_lo: np.ndarray, domain_hi: np.ndarray,
              periodic: np.ndarray, dim: int) -> CellGrid:
    """Grid with cells no smaller than `cell_size`: periodic axes span the domain exactly,
    open axes span the particles' bounding box."""
    if len(pos):  # column by column: pos.min(axis=0) took 30x as long on 28k points
        return grid_from_bounds([pos[:, a].min() for a in range(3)],
                                [pos[:, a].max() for a in range(3)], cell_size, domain_lo,
                                domain_hi, periodic, dim)
    return grid_from_bounds(np.zeros(3), np.zeros(3), cell_size, domain_lo, domain_hi, periodic,
                            dim)


def grid_from_bounds(lo: np.ndarray, hi: np.ndarray, cell_size: float, domain_lo: np.ndarray,
                     domain_hi: np.ndarray, periodic: np.ndarray, dim: int) -> CellGrid:
    """make_grid's grid from the particles' bounding box [lo, hi] (per axis), which a backend
    may reduce where the positions are (a device)."""
    origin = np.zeros(3)
    shape = np.ones(3, dtype=np.int64)
    box_length = np.zeros(3)
    active_axes = (0, 2) if dim == 2 else (0, 1, 2)
    for axis in active_axes:
        if periodic[axis]:
            length = domain_hi[axis] - domain_lo[axis]
            n = int(np.floor(length / cell_size))
            if n < 3:
                raise ValueError(
                    f"periodic axis {axis} is {length:g} m long, shorter than 3 interaction "
                    f"radii ({3 * cell_size:g} m): lengthen the domain along it")
            origin[axis] = domain_lo[axis]
            shape[axis] = n
            box_length[axis] = length
        else:
            low, high = float(lo[axis]), float(hi[axis])
            origin[axis] = low - 1e-9 * max(1.0, abs(low))
            shape[axis] = max(1, int(np.floor((high - origin[axis]) / cell_size)) + 1)
    if dim == 2:
        origin[1] = float(lo[1])
    cells = int(np.prod(shape))
    if cells > 200_000_000:
        raise ValueError(f"the cell grid would have {cells} cells: particles are spread far apart "
                         "(one has probably escaped the domain)")
    return CellGrid(origin, float(cell_size), shape, box_length)


@njit(cache=True)
def cell_coordinate(x, origin, cell_size, n, periodic_length):
    """The cell index of coordinate x along one axis, wrapped on a periodic axis and clamped
    to the grid on an open one (math.floor: a device function takes no NumPy ufunc)."""
    c = int(math.floor((x - origin) / cell_size))
    if periodic_length > 0.0:
        c = c % n
    elif c < 0:
        c = 0
    elif c >= n:
        c = n - 1
    return c


@njit(cache=True, inline="always")
def _adjacent_axis(c, n, periodic_length):
    """A cell coordinate one step off the grid wrapped along a periodic axis; -1 elsewhere."""
    if periodic_length > 0.0:
        return c % n
    if c < 0 or c >= n:
        return -1
    return c


#: the 3 x 3 x 3 block of cells around a cell, visited by `adjacent_cell`
ADJACENT_CELLS = 27


@njit(cache=True, inline="always")
def adjacent_cell(cx, cy, cz, offset, shape, box_length):
    """The linear index of cell number `offset` (0 .. 26) of the 3 x 3 x 3 block around
    (cx, cy, cz), or -1 where it lies beyond a non-periodic side of the grid."""
    kx = _adjacent_axis(cx + offset % 3 - 1, shape[0], box_length[0])
    ky = _adjacent_axis(cy + (offset // 3) % 3 - 1, shape[1], box_length[1])
    kz = _adjacent_axis(cz + offset // 9 - 1, shape[2], box_length[2])
    if kx < 0 or ky < 0 or kz < 0:
        return -1
    return kx + shape[0] * (ky + shape[1] * kz)


@njit(cache=True, inline="always")
def cell_id(pos, i, origin, cell_size, shape, box_length):
    """The linear cell index of point i (x fastest): the body of cell_ids."""
    cx = cell_coordinate(pos[i, 0], origin[0], cell_size, shape[0], box_length[0])
    cy = cell_coordinate(pos[i, 1], origin[1], cell_size, shape[1], box_length[1])
    cz = cell_coordinate(pos[i, 2], origin[2], cell_size, shape[2], box_length[2])
    return cx + shape[0] * (cy + shape[1] * cz)


@njit(cache=True, parallel=True)
def cell_ids(pos, origin, cell_size, shape, box_length):
    """Linear cell index of each particle (x fastest). A parallel loop: the body, with its array
    arguments, in a serial loop took 10x as long (docs/architecture.md)."""
    n = pos.shape[0]
    ids = np.empty(n, dtype=np.int64)
    for i in prange(n):
        ids[i] = cell_id(pos, i, origin, cell_size, shape, box_length)
    return ids


@njit(cache=True)
def counting_sort(ids, n_cells):
    """Counting sort by cell: returns (order, cell_start) with the particles of cell c at
    order[cell_start[c]:cell_start[c+1]], in their original relative order (stable)."""
    counts = np.zeros(n_cells + 1, dtype=np.int64)
    for i in range(ids.shape[0]):
        counts[ids[i] + 1] += 1
    for c in range(n_cells):
        counts[c + 1] += counts[c]
    cell_start = counts.copy()
    fill = counts[:-1].copy()
    order = np.empty(ids.shape[0], dtype=np.int64)
    for i in range(ids.shape[0]):
        c = ids[i]
        order[fill[c]] = i
        fill[c] += 1
    return order, cell_start


def cell_sort(pos, cell_size, domain_lo, domain_hi, periodic, dim):
    """The cell grid over `pos`, the permutation that sorts the points by cell and each cell's
    start in it: (grid, order, cell_start)."""
    grid = make_grid(pos, cell_size, domain_lo, domain_hi, periodic, dim)
    ids = cell_ids(pos, grid.origin, grid.cell_size, grid.shape, grid.box_length)
    order, cell_start = counting_sort(ids, grid.count)
    return grid, order, cell_start


@njit(cache=True, inline="always")
def minimum_image(d, length):
    """Shortest signed separation along a periodic axis of the given length (0: open axis)."""
    if length > 0.0:
        half = 0.5 * length
        if d > half:
            d -= length
        elif d < -half:
            d += length
    return d


def periodic_axes(box_length) -> tuple:
    """(x, y, z) periodic or not, from the box lengths (0: open): a compiled loop's key."""
    return tuple(bool(length > 0.0) for length in box_length)


@njit(cache=True, inline="always")
def with_open_axes(box_length, periodic):
    """The box lengths as a tuple, a constant 0 along the axes that the constant `periodic`
    leaves open, so that minimum_image's test falls away there (compiled.PerChoice)."""
    return (box_length[0] if periodic[0] else 0.0, box_length[1] if periodic[1] else 0.0,
            box_length[2] if periodic[2] else 0.0)


@njit(cache=True, inline="always")
def separation(pos_a, i, pos_b, j, box_length):
    """pos_a[i] - pos_b[j], with the minimum image along the periodic axes."""
    return (minimum_image(pos_a[i, 0] - pos_b[j, 0], box_length[0]),
            minimum_image(pos_a[i, 1] - pos_b[j, 1], box_length[1]),
            minimum_image(pos_a[i, 2] - pos_b[j, 2], box_length[2]))


#: a point set sorted on a cell grid, as one argument of the loops: the points of cell c are
#: order[cell_start[c]:cell_start[c + 1]]; the grid is CellGrid's (CellGrid.sorted_cells)
SortedCells = namedtuple("SortedCells", ["order", "cell_start", "origin", "cell_size", "shape",
                                         "box_length"])


def _fill_choices(query_pos, target_pos, cells, *rest):
    return (periodic_axes(cells.box_length),)


@njit(cache=True, inline="always")
def fill_row(i, query_pos, target_pos, cells, lengths, cutoff2, exclude_self, table):
    """Row i of a neighbour table: the targets in the 27 cells around query point i closer than
    sqrt(cutoff2), written to table[i] up to its width; returns their count (which may exceed
    the width: the caller grows the table). `lengths`: the box lengths (0 on open axes). The
    row body of fill_neighbor_table, which a backend's loop calls once per query point."""
    order, cell_start, origin, cell_size, shape = (cells.order, cells.cell_start, cells.origin,
                                                   cells.cell_size, cells.shape)
    capacity = table.shape[1]
    cx = cell_coordinate(query_pos[i, 0], origin[0], cell_size, shape[0], lengths[0])
    cy = cell_coordinate(query_pos[i, 1], origin[1], cell_size, shape[1], lengths[1])
    cz = cell_coordinate(query_pos[i, 2], origin[2], cell_size, shape[2], lengths[2])
    found = 0
    for offset in range(ADJACENT_CELLS):
        cell = adjacent_cell(cx, cy, cz, offset, shape, lengths)
        if cell < 0:
            continue
        for s in range(cell_start[cell], cell_start[cell + 1]):
            j = order[s]
            if exclude_self and j == i:
                continue
            rx, ry, rz = separation(query_pos, i, target_pos, j, lengths)
            if rx * rx + ry * ry + rz * rz < cutoff2:
                if found < capacity:
                    table[i, found] = j
                found += 1
    return found


def _fill_neighbor_table(periodic):
    @njit(cache=True, parallel=True)
    def fill(query_pos, target_pos, cells, cutoff, exclude_self, pairs):
        table = pairs.table
        counts = pairs.counts
        box_length = cells.box_length
        cutoff2 = cutoff * cutoff
        for i in prange(query_pos.shape[0]):
            lengths = with_open_axes(box_length, periodic)
            counts[i] = fill_row(i, query_pos, target_pos, cells, lengths, cutoff2, exclude_self,
                                 table)
        largest = 0
        for i in range(query_pos.shape[0]):
            if counts[i] > largest:
                largest = counts[i]
        return largest

    return fill


#: For each query point, the target indices closer than `cutoff` (strictly), via the cell list:
#: fill_neighbor_table(query_pos, target_pos, cells, cutoff, exclude_self, pairs), the targets
#: sorted on `cells` (SortedCells). Writes at most pairs.table.shape[1] entries per query and the
#: true count into pairs.counts; returns the largest count so that the caller can detect an
#: overflow. Compiled once per set of periodic axes (compiled.PerChoice).
fill_neighbor_table = PerChoice(_fill_neighbor_table, _fill_choices)


#: a neighbour table as one argument of the loops: row i lists counts[i] partners in table[i]
Pairs = namedtuple("Pairs", ["table", "counts"])


class NeighborTable:
    """Neighbours of every query point among a target set, within cutoff = support + skin."""

    def pairs(self) -> Pairs:
        return Pairs(self.table, self.counts)

    def __init__(self, capacity: int = 48, fill=None):
        """fill: the loop that fills the rows, a backend's fill_neighbor_table (default: this
        module's, the CPU's)."""
        self.fill = fill_neighbor_table if fill is None else fill
        self.table = np.zeros((0, capacity), dtype=np.int32)
        self.counts = np.zeros(0, dtype=np.int32)

    def build(self, query_pos, target_pos, grid: CellGrid, order, cell_start, cutoff: float,
              exclude_self: bool) -> None:
        n = query_pos.shape[0]
        capacity = self.table.shape[1]
        while True:
            if self.table.shape != (n, capacity):
                self.table = np.zeros((n, capacity), dtype=np.int32)
                self.counts = np.zeros(n, dtype=np.int32)
            largest = self.fill(query_pos, target_pos, grid.sorted_cells(order, cell_start),
                                cutoff, exclude_self, self.pairs())
            if largest <= capacity:
                break
            capacity = int(largest * 1.25) + 4  # grow and rebuild: never truncate

    @property
    def capacity(self) -> int:
        return self.table.shape[1]


def brute_force_pairs(pos: np.ndarray, cutoff: float, box_length: np.ndarray) -> set:
    """The oracle: every (i, j), i != j, with minimum-image distance < cutoff, by O(N^2) search."""
    d = pos[:, None, :] - pos[None, :, :]
    for axis in range(3):
        if box_length[axis] > 0:
            d[..., axis] -= box_length[axis] * np.round(d[..., axis] / box_length[axis])
    r2 = np.einsum("ijk,ijk->ij", d, d)
    np.fill_diagonal(r2, np.inf)
    i, j = np.nonzero(r2 < cutoff * cutoff)
    return set(zip(i.tolist(), j.tolist()))
