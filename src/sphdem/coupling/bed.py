"""The bed as the fluid sees it (docs/paper_model.md 4.5): the grains that rest in the bed (not mobilised)
are part of the fixed boundary. The fluid meets them as boundary particles on its own lattice,
`wall_layers` deep under the bed surface, regenerated from the grains at every neighbour-list
rebuild, so that the boundary follows the bed as it erodes or grows."""
import math
from collections import namedtuple
from dataclasses import dataclass

import numpy as np
from numba import njit

#: the bed surface as the loops take it (BedSurface.grid): the tops (nx, ny) of the lattice
#: columns from column `first` (2,), the lattice's origin (3,) and spacing, and whether the
#: columns run along y too (3D)
SurfaceGrid = namedtuple("SurfaceGrid", ["tops", "first", "origin", "dx", "three_d"])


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
def surface_top(x, y, surface):
    """The bed surface above the point (x, y) (SurfaceGrid): the top of its column, -inf off
    the bed."""
    ix, iy = surface_column(x, y, surface)
    if 0 <= ix < surface.tops.shape[0] and 0 <= iy < surface.tops.shape[1]:
        return surface.tops[ix, iy]
    return -math.inf


@njit(cache=True)
def _tops_at(pos, surface, out):
    for k in range(pos.shape[0]):
        out[k] = surface_top(pos[k, 0], pos[k, 1], surface)


@njit(cache=True)
def _columns_of(pos, surface, ix, iy):
    for k in range(pos.shape[0]):
        ix[k], iy[k] = surface_column(pos[k, 0], pos[k, 1], surface)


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


@dataclass
class BedSurface:
    """Top (max z + radius) of the resting grains per lattice column, on a dense grid of
    columns starting at column index `first`; -inf where no resting grain stands."""

    first: np.ndarray  # (2,) int64 column index of tops[0, 0]
    tops: np.ndarray  # (nx, ny)
    lattice: BedLattice

    def column_of(self, pos):
        """The column indices (ix, iy) of each point, from column `first` (surface_column)."""
        ix = np.empty(len(pos), dtype=np.int64)
        iy = np.empty(len(pos), dtype=np.int64)
        _columns_of(np.ascontiguousarray(pos, dtype=np.float64), self.grid(), ix, iy)
        return ix, iy

    def top_at(self, pos) -> np.ndarray:
        """The bed surface above each point (-inf off the bed): surface_top."""
        out = np.empty(len(pos))
        _tops_at(np.ascontiguousarray(pos, dtype=np.float64), self.grid(), out)
        return out

    def grid(self) -> SurfaceGrid:
        """The surface as the loops take it (surface_top)."""
        lattice = self.lattice
        return SurfaceGrid(np.ascontiguousarray(self.tops, dtype=np.float64),
                           np.asarray(self.first, dtype=np.int64),
                           np.asarray(lattice.origin, dtype=np.float64), float(lattice.dx),
                           lattice.dim == 3)

    def columns(self):
        """(column indices (n, 2), tops (n,)) of the columns that hold resting grains."""
        filled = np.argwhere(np.isfinite(self.tops))
        return filled + self.first[None, :], self.tops[filled[:, 0], filled[:, 1]]


#: no bed surface: every point is above it (surface_top gives -inf)
NO_SURFACE = SurfaceGrid(np.full((0, 0), -np.inf), np.zeros(2, dtype=np.int64), np.zeros(3), 1.0,
                         False)


def bed_surface(grain_pos, grain_radius, resting, lattice: BedLattice) -> BedSurface:
    """The surface of the resting grains, column by column."""
    in_bed = resting & (grain_pos[:, 0] >= lattice.x_range[0]) \
        & (grain_pos[:, 0] <= lattice.x_range[1])
    pos = grain_pos[in_bed]
    empty = BedSurface(np.zeros(2, np.int64), np.full((0, 0), -np.inf), lattice)
    if len(pos) == 0:
        return empty
    probe = BedSurface(np.zeros(2, np.int64), empty.tops, lattice)
    ix, iy = probe.column_of(pos)
    first = np.array([ix.min(), iy.min()])
    tops = np.full((ix.max() - first[0] + 1, iy.max() - first[1] + 1), -np.inf)
    np.maximum.at(tops, (ix - first[0], iy - first[1]), pos[:, 2] + grain_radius[in_bed])
    return BedSurface(first, tops, lattice)


def bed_boundary_points(surface: BedSurface):
    """The lattice nodes under each column's surface, down to the floor: a level
    z_ref - (j + 1/2) dx is in the bed when its top face z_ref - j dx lies below the column's top
    plus the tolerance. Filled to the floor (at least `layers` deep), because a column only a few
    layers deep leaves the side of a step in the bed open: water ran in under a bed that was a
    lid of `layers` levels (the eroded face of the flushing's sand layer)."""
    lattice = surface.lattice
    columns, tops = surface.columns()
    dx = lattice.dx
    z_ref = lattice.origin[2]
    first = np.ceil((z_ref - tops - lattice.tolerance) / dx).astype(np.int64)
    depth = tops.max(initial=z_ref) + lattice.tolerance - lattice.floor_z
    levels = max(lattice.layers, int(np.ceil(depth / dx)) + 1)
    j = first[:, None] + np.arange(levels)[None, :]
    z = z_ref - (j + 0.5) * dx
    keep = z - 0.5 * dx >= lattice.floor_z - 1e-9 * dx
    n_col = np.repeat(np.arange(len(columns)), levels).reshape(j.shape)
    col = columns[n_col[keep]]
    pts = np.zeros((int(keep.sum()), 3))
    pts[:, 0] = lattice.origin[0] + (col[:, 0] + 0.5) * dx
    if lattice.dim == 3:
        pts[:, 1] = lattice.origin[1] + (col[:, 1] + 0.5) * dx
    pts[:, 2] = z[keep]
    return pts


def lattice_cells(pos, lattice: BedLattice) -> np.ndarray:
    """One integer key per point: the bed lattice cell (of side dx) that holds it."""
    dx = lattice.dx
    ix = np.floor((pos[:, 0] - lattice.origin[0]) / dx).astype(np.int64)
    iy = np.floor((pos[:, 1] - lattice.origin[1]) / dx).astype(np.int64) \
        if lattice.dim == 3 else np.zeros(len(pos), np.int64)
    iz = np.floor((lattice.origin[2] - pos[:, 2]) / dx).astype(np.int64)
    span = np.int64(1 << 20)  # |index| < 2^19 on any axis: 5e5 cells of dx
    return ((ix + span // 2) * span + (iy + span // 2)) * span + (iz + span // 2)


def clear_of_fluid(points, fluid_pos, lattice: BedLattice) -> np.ndarray:
    """The bed points whose lattice cell holds no fluid particle. Water that has run into a
    column of the bed (grains that moved and came to rest again over it) stays water: a boundary
    particle laid on top of a fluid particle would throw it out of the flume."""
    if len(points) == 0 or len(fluid_pos) == 0:
        return points
    occupied = lattice_cells(fluid_pos, lattice)
    return points[~np.isin(lattice_cells(points, lattice), occupied)]


class SurfaceHold:
    """The bed surface with a delay on descent: a column's top follows the resting grains up at
    once, and down only once they have stood lower for `hold_time`. A bed shaken by a passing
    wave (the weakly compressible water's acoustic ringing, the grains' own elastic waves) does
    not open holes in the fluid's floor for the water to fall into; a bed that erodes is
    followed `hold_time` late (docs/model.md)."""

    def __init__(self, hold_time: float):
        self.hold_time = hold_time
        self.tops = {}  # column (ix, iy) -> the top the fluid sees
        self.lower_since = {}  # column -> when the resting top first stood below it

    def apply(self, surface: BedSurface, time: float) -> BedSurface:
        columns, tops = surface.columns()
        resting = {tuple(c): top for c, top in zip(columns.tolist(), tops)}
        for column in set(resting) | set(self.tops):
            now_top = resting.get(column, -np.inf)
            if now_top >= self.tops.get(column, -np.inf):
                self.tops[column] = now_top
                self.lower_since.pop(column, None)
            elif time - self.lower_since.setdefault(column, time) >= self.hold_time:
                self.tops[column] = now_top
                del self.lower_since[column]
        self.tops = {c: top for c, top in self.tops.items() if np.isfinite(top)}
        return dense_surface(self.tops, surface.lattice)

    def state(self) -> dict:
        """For checkpoints: (n, 2) columns, their tops and since-times (nan: not descending)."""
        columns = sorted(self.tops)
        return {"columns": np.array(columns, dtype=np.int64).reshape(-1, 2),
                "tops": np.array([self.tops[c] for c in columns]),
                "since": np.array([self.lower_since.get(c, np.nan) for c in columns])}

    def restore(self, state: dict) -> None:
        self.tops, self.lower_since = {}, {}
        for column, top, since in zip(state["columns"].tolist(), state["tops"],
                                      state["since"]):
            self.tops[tuple(column)] = float(top)
            if np.isfinite(since):
                self.lower_since[tuple(column)] = float(since)


def dense_surface(tops: dict, lattice: BedLattice) -> BedSurface:
    """A BedSurface from {column (ix, iy): finite top}; columns not in `tops` are empty."""
    if not tops:
        return BedSurface(np.zeros(2, np.int64), np.full((0, 0), -np.inf), lattice)
    index = np.array(list(tops), dtype=np.int64)
    first = index.min(axis=0)
    grid = np.full(tuple(index.max(axis=0) - first + 1), -np.inf)
    grid[index[:, 0] - first[0], index[:, 1] - first[1]] = list(tops.values())
    return BedSurface(first, grid, lattice)
