"""The bed as the fluid sees it (docs/paper_model.md 4.5): the grains that rest in the bed (not mobilised)
are part of the fixed boundary. The fluid meets them as boundary particles on its own lattice,
`wall_layers` deep under the bed surface, regenerated from the grains at every neighbour-list
rebuild, so that the boundary follows the bed as it erodes or grows.

The rebuild runs where the state is, as a backend's loops over grains, columns, fluid particles
and lattice nodes (the CPU's below; the CUDA backend's kernels in backends/cuda_bed.py run the
same bodies), on a fixed grid of columns over the fluid's domain (BedColumns): the tops of the
resting grains (column_tops), the hold on descent (hold_columns), the lattice nodes under the
tops whose cells hold no water (mark_fluid_cells, bed_node_flags) and their positions
(bed_nodes). `lay_bed` composes them; what comes back to the host is two numbers, the highest
top and the count of nodes kept."""
import math
from collections import namedtuple
from dataclasses import dataclass

import numpy as np
from numba import njit, prange

from ..state import FLUID

#: the bed surface as the loops take it (BedSurface.grid): the tops (nx, ny) of the lattice
#: columns from column `first` (2,), the lattice's origin (3,) and spacing, and whether the
#: columns run along y too (3D)
SurfaceGrid = namedtuple("SurfaceGrid", ["tops", "first", "origin", "dx", "three_d"])
#: the lattice levels the loops visit under each column: `levels` from the column's first level
#: under its top, the tolerance of a filled level and the floor (bed_levels)
BedLevels = namedtuple("BedLevels", ["levels", "tolerance", "floor_z"])
#: no column, no lattice node (a grain off the bed, a fluid particle in no bed cell)
OFF_GRID = -1
#: a level stands on the floor when its bottom face lies above it, less this share of dx (the
#: rounding of z_ref - (j + 1/2) dx)
FLOOR_SLACK = 1e-9


@njit(cache=True, inline="always")
def column_index(coordinate, origin, dx):
    """The lattice column of a coordinate along one axis: floor((x - x0) / dx)."""
    return int(math.floor((coordinate - origin) / dx))


@njit(cache=True, inline="always")
def surface_column(x, y, surface):
    """The column (ix, iy) of the point (x, y) on the SurfaceGrid, counted from its `first`
    (iy = 0 in 2D, where the columns run along x only)."""
    ix = column_index(x, surface.origin[0], surface.dx) - surface.first[0]
    iy = -surface.first[1]
    if surface.three_d:
        iy += column_index(y, surface.origin[1], surface.dx)
    return ix, iy


@njit(cache=True, inline="always")
def grid_cell(ix, iy, surface):
    """The flat index ix ny + iy of column (ix, iy) on the grid, OFF_GRID off it."""
    if 0 <= ix < surface.tops.shape[0] and 0 <= iy < surface.tops.shape[1]:
        return ix * surface.tops.shape[1] + iy
    return OFF_GRID


@njit(cache=True, inline="always")
def surface_top(x, y, surface):
    """The bed surface above the point (x, y) (SurfaceGrid): the top of its column, -inf off
    the bed."""
    ix, iy = surface_column(x, y, surface)
    if grid_cell(ix, iy, surface) == OFF_GRID:
        return -math.inf
    return surface.tops[ix, iy]


@njit(cache=True, inline="always")
def first_level(top, surface, tolerance):
    """The highest level j in the bed under a column's top: the first whose top face
    z_ref - j dx lies below top + tolerance, j = ceil((z_ref - top - tolerance) / dx)."""
    return int(math.ceil((surface.origin[2] - top - tolerance) / surface.dx))


@njit(cache=True, inline="always")
def level_height(j, surface):
    """The height of lattice level j: z_ref - (j + 1/2) dx."""
    return surface.origin[2] - (j + 0.5) * surface.dx


@njit(cache=True, inline="always")
def grain_column_top(k, pos, radius, in_bed, x_range, surface):
    """(the flat column, the top z + R) of grain k where it makes the bed (in_bed, x inside
    x_range: a flume's sand pit, not its rigid floor); OFF_GRID otherwise or off the grid
    (column_tops' grain body)."""
    if not in_bed[k] or pos[k, 0] < x_range[0] or pos[k, 0] > x_range[1]:
        return OFF_GRID, -math.inf
    ix, iy = surface_column(pos[k, 0], pos[k, 1], surface)
    return grid_cell(ix, iy, surface), pos[k, 2] + radius[k]


@njit(cache=True)
def column_tops(pos, radius, in_bed, x_range, surface, tops):
    """The bed surface: tops[column] = max (z + R) of its grains that make the bed, -inf where
    none does (`tops` is surface.tops; serial, since a column's grains share its entry)."""
    ny = tops.shape[1]
    for c in range(tops.shape[0] * ny):
        tops[c // ny, c % ny] = -math.inf
    for k in range(pos.shape[0]):
        c, top = grain_column_top(k, pos, radius, in_bed, x_range, surface)
        if c != OFF_GRID and top > tops[c // ny, c % ny]:
            tops[c // ny, c % ny] = top


@njit(cache=True, inline="always")
def held_top(resting_top, seen_top, lower_since, time, hold_time):
    """One column under the hold on descent (SurfaceHold): the top the fluid sees follows the
    resting grains' top up at once, and down once it has stood lower for hold_time. Returns
    (the top seen, since when the resting top stands lower: nan while it does not)."""
    if resting_top >= seen_top:
        return resting_top, math.nan
    if math.isnan(lower_since):
        lower_since = time
    if time - lower_since >= hold_time:
        return resting_top, math.nan
    return seen_top, lower_since


@njit(cache=True, parallel=True)
def hold_columns(resting_tops, seen_tops, lower_since, time, hold_time):
    """held_top of every column: seen_tops and lower_since updated in place."""
    ny = resting_tops.shape[1]
    for c in prange(resting_tops.shape[0] * ny):
        ix, iy = c // ny, c % ny
        top, since = held_top(resting_tops[ix, iy], seen_tops[ix, iy], lower_since[ix, iy],
                              time, hold_time)
        seen_tops[ix, iy] = top
        lower_since[ix, iy] = since


def highest_top(tops) -> float:
    """The highest column top (-inf for a bed with none)."""
    return float(tops.max(initial=-math.inf))


@njit(cache=True, inline="always")
def fluid_node(i, pos, kind, surface, layout):
    """The lattice node (flat: column x levels + level under the column's first) whose cell
    holds particle i, where i is water over a column of the bed within its levels; OFF_GRID
    otherwise (mark_fluid_cells' body). The cell of level j spans z_ref - (j + 1) dx to
    z_ref - j dx."""
    if kind[i] != FLUID:
        return OFF_GRID
    ix, iy = surface_column(pos[i, 0], pos[i, 1], surface)
    c = grid_cell(ix, iy, surface)
    if c == OFF_GRID or not math.isfinite(surface.tops[ix, iy]):
        return OFF_GRID
    j = int(math.floor((surface.origin[2] - pos[i, 2]) / surface.dx))
    level = j - first_level(surface.tops[ix, iy], surface, layout.tolerance)
    if 0 <= level < layout.levels:
        return c * layout.levels + level
    return OFF_GRID


@njit(cache=True, parallel=True)
def mark_fluid_cells(pos, kind, surface, layout, occupied):
    """occupied[node] = 1 for every lattice node whose cell holds water (fluid_node); the
    caller zeroes `occupied` (two particles in one cell store the same 1)."""
    for i in prange(pos.shape[0]):
        node = fluid_node(i, pos, kind, surface, layout)
        if node != OFF_GRID:
            occupied[node] = 1


@njit(cache=True, inline="always")
def bed_node_kept(node, surface, layout, occupied):
    """Whether lattice node `node` (column node // levels, level node % levels under its first)
    is a bed boundary particle: its column holds the bed, the node stands on or above the
    floor, and no water is in its cell (bed_node_flags' body). Filled to the floor (at least
    `layers` deep), because a column only a few layers deep leaves the side of a step in the
    bed open: water ran in under a bed that was a lid of `layers` levels (the eroded face of the
    flushing's sand layer). Water that has run into a column of the bed (grains that moved and
    came to rest again over it) stays water: a boundary particle laid on top of a fluid particle
    would throw it out of the flume."""
    ny = surface.tops.shape[1]
    c = node // layout.levels
    top = surface.tops[c // ny, c % ny]
    if not math.isfinite(top) or occupied[node] != 0:
        return False
    z = level_height(first_level(top, surface, layout.tolerance) + node % layout.levels, surface)
    return z - 0.5 * surface.dx >= layout.floor_z - FLOOR_SLACK * surface.dx


@njit(cache=True, parallel=True)
def bed_node_flags(surface, layout, occupied, kept):
    """kept[node] = bed_node_kept for every node of the columns' levels."""
    for node in prange(kept.shape[0]):
        kept[node] = bed_node_kept(node, surface, layout, occupied)


@njit(cache=True, inline="always")
def bed_node_position(node, surface, layout):
    """(x, y, z) of a lattice node: its column's centre (y = 0 in 2D) at its level's height."""
    ny = surface.tops.shape[1]
    c = node // layout.levels
    ix, iy = c // ny, c % ny
    x = surface.origin[0] + (ix + surface.first[0] + 0.5) * surface.dx
    y = 0.0
    if surface.three_d:
        y = surface.origin[1] + (iy + surface.first[1] + 0.5) * surface.dx
    j = first_level(surface.tops[ix, iy], surface, layout.tolerance) + node % layout.levels
    return x, y, level_height(j, surface)


@njit(cache=True, parallel=True)
def bed_nodes(nodes, surface, layout, pid_start, pos, pid):
    """pos[r] = the position of node nodes[r], pid[r] = pid_start + r."""
    for r in prange(nodes.shape[0]):
        x, y, z = bed_node_position(nodes[r], surface, layout)
        pos[r, 0] = x
        pos[r, 1] = y
        pos[r, 2] = z
        pid[r] = pid_start + r


@dataclass
class BedLattice:
    """Where bed boundary particles may sit: columns of width dx from `origin` (x, y) and levels
    z_ref - (j + 1/2) dx, on the fluid's lattice above a bed whose initial top is z_ref."""

    origin: np.ndarray  # (3,) lattice corner; origin[2] is z_ref
    dx: float
    layers: int
    floor_z: float  # no bed particle below this (the tank floor's own boundary starts there)
    tolerance: float  # a column counts as filled to a level when its top is within this of it
    dim: int
    #: the bed's extent along x (a flume's sand pit): grains resting elsewhere (on a rigid floor)
    #: stay grains for the fluid, and no bed particle doubles the floor's own boundary
    x_range: tuple = (-np.inf, np.inf)

    def columns(self, lo, hi) -> "BedColumns":
        """The grid of columns over the box lo..hi (the fluid's domain), cut to x_range: a
        grain outside it makes no bed."""
        axes = (0, 1) if self.dim == 3 else (0,)
        if not all(np.isfinite(lo[a]) and np.isfinite(hi[a]) for a in axes):
            raise ValueError(f"the bed's columns need a finite domain, not {lo} to {hi}")
        x_lo = max(float(lo[0]), self.x_range[0])
        x_hi = min(float(hi[0]), self.x_range[1])
        first = [column_index(x_lo, self.origin[0], self.dx), 0]
        last = [column_index(x_hi, self.origin[0], self.dx), 0]
        if self.dim == 3:
            first[1] = column_index(float(lo[1]), self.origin[1], self.dx)
            last[1] = column_index(float(hi[1]), self.origin[1], self.dx)
        first = np.array(first, dtype=np.int64)
        return BedColumns(first, (int(last[0] - first[0] + 1), int(last[1] - first[1] + 1)))

    def levels(self, highest: float) -> BedLevels:
        """The levels the rebuild visits under each column: down to the floor from the highest
        top (and at least `layers`)."""
        depth = max(highest, self.origin[2]) + self.tolerance - self.floor_z
        return BedLevels(max(self.layers, int(math.ceil(depth / self.dx)) + 1),
                         float(self.tolerance), float(self.floor_z))


@dataclass
class BedColumns:
    """The fixed grid of lattice columns a bed's surface is kept on: `shape` (nx, ny) columns
    from column index `first` (2,)."""

    first: np.ndarray
    shape: tuple

    @property
    def count(self) -> int:
        return self.shape[0] * self.shape[1]


@dataclass
class BedSurface:
    """Top (max z + radius) of the resting grains per lattice column, on the grid of columns
    starting at column index `first`; -inf where no resting grain stands."""

    first: np.ndarray  # (2,) int64 column index of tops[0, 0]
    tops: np.ndarray  # (nx, ny)
    lattice: BedLattice

    def grid(self) -> SurfaceGrid:
        """The surface as the loops take it (surface_top)."""
        lattice = self.lattice
        return SurfaceGrid(self.tops, self.first, np.asarray(lattice.origin, dtype=np.float64),
                           float(lattice.dx), lattice.dim == 3)


#: no bed surface: every point is above it (surface_top gives -inf)
NO_SURFACE = SurfaceGrid(np.full((0, 0), -np.inf), np.zeros(2, dtype=np.int64), np.zeros(3), 1.0,
                         False)


class SurfaceHold:
    """The bed surface with a delay on descent (held_top): a column's top follows the resting
    grains up at once, and down only once they have stood lower for `hold_time`. A bed shaken
    by a passing wave (the weakly compressible water's acoustic ringing, the grains' own elastic
    waves) does not open holes in the fluid's floor for the water to fall into; a bed that
    erodes is followed `hold_time` late (docs/model.md). Its two arrays live where the
    backend keeps the state."""

    def __init__(self, hold_time: float, columns: BedColumns):
        self.hold_time = hold_time
        self.columns = columns
        self.tops = np.full(columns.shape, -np.inf)  # the tops the fluid sees
        self.lower_since = np.full(columns.shape, np.nan)  # nan: not descending

    def apply(self, resting_tops, time: float, backend) -> np.ndarray:
        """The tops the fluid sees, after the resting grains' tops of this rebuild."""
        backend.hold_columns(resting_tops, self.tops, self.lower_since, time, self.hold_time)
        return self.tops

    def state(self) -> dict:
        """For checkpoints (the state on the host): (n, 2) columns with a top, their tops and
        since-times (nan: not descending)."""
        held = np.argwhere(np.isfinite(self.tops))
        return {"columns": held + self.columns.first[None, :],
                "tops": self.tops[held[:, 0], held[:, 1]],
                "since": self.lower_since[held[:, 0], held[:, 1]]}

    def restore(self, state: dict) -> None:
        self.tops = np.full(self.columns.shape, -np.inf)
        self.lower_since = np.full(self.columns.shape, np.nan)
        cells = np.asarray(state["columns"], dtype=np.int64).reshape(-1, 2) - self.columns.first
        on_grid = np.all((cells >= 0) & (cells < np.array(self.columns.shape)), axis=1)
        ix, iy = cells[on_grid, 0], cells[on_grid, 1]
        self.tops[ix, iy] = np.asarray(state["tops"])[on_grid]
        self.lower_since[ix, iy] = np.asarray(state["since"])[on_grid]


def bed_surface(backend, lattice: BedLattice, columns: BedColumns, grain_pos, grain_radius,
                in_bed, time: float = 0.0, hold: SurfaceHold | None = None) -> BedSurface:
    """The surface the fluid stands on: the tops of the grains `in_bed`, column by column, held
    on descent by `hold` where there is one."""
    tops = backend.empty(columns.shape, np.float64)  # column_tops sets every column
    x_range = np.asarray(lattice.x_range, dtype=np.float64)
    resting = BedSurface(columns.first, tops, lattice)
    backend.column_tops(grain_pos, grain_radius, in_bed, x_range, resting.grid(), tops)
    if hold is not None:
        tops = hold.apply(tops, time, backend)
    return BedSurface(columns.first, tops, lattice)


def bed_particle_nodes(backend, surface: BedSurface, fluid_pos, fluid_kind, pid_start: int):
    """(positions (n, 3), pids pid_start + 0..n-1) of the bed boundary particles under
    `surface`: the lattice nodes bed_node_kept keeps, in column order and down each column."""
    grid = surface.grid()
    layout = surface.lattice.levels(backend.highest_top(surface.tops))
    nodes = surface.tops.shape[0] * surface.tops.shape[1] * layout.levels
    occupied = backend.full(nodes, 0, np.uint8)
    backend.mark_fluid_cells(fluid_pos, fluid_kind, grid, layout, occupied)
    kept = backend.empty(nodes, np.bool_)
    backend.bed_node_flags(grid, layout, occupied, kept)
    index = backend.nonzero_rows(kept)
    pos = backend.empty((len(index), 3), np.float64)
    pid = backend.empty(len(index), np.int64)
    if len(index):
        backend.bed_nodes(index, grid, layout, pid_start, pos, pid)
    return pos, pid
