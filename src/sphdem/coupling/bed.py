"""The bed as the fluid sees it (MODEL.md 4.5): the grains that rest in the bed (not mobilised)
are part of the fixed boundary. The fluid meets them as boundary particles on its own lattice,
`wall_layers` deep under the bed surface, regenerated from the grains at every neighbour-list
rebuild, so that the boundary follows the bed as it erodes or grows."""
from dataclasses import dataclass

import numpy as np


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


def bed_surface(grain_pos, grain_radius, resting, lattice: BedLattice):
    """Top (max z + radius) of the resting grains in each lattice column; returns the column
    indices (n, 2) and their tops (n,)."""
    dx = lattice.dx
    pos = grain_pos[resting]
    top = pos[:, 2] + grain_radius[resting]
    ix = np.floor((pos[:, 0] - lattice.origin[0]) / dx).astype(np.int64)
    iy = np.floor((pos[:, 1] - lattice.origin[1]) / dx).astype(np.int64) if lattice.dim == 3 \
        else np.zeros_like(ix)
    if len(ix) == 0:
        return np.zeros((0, 2), np.int64), np.zeros(0)
    columns, inverse = np.unique(np.stack([ix, iy], axis=1), axis=0, return_inverse=True)
    tops = np.full(len(columns), -np.inf)
    np.maximum.at(tops, inverse.ravel(), top)
    return columns, tops


def bed_boundary_points(columns, tops, lattice: BedLattice):
    """The lattice nodes of the `layers` top levels under each column's surface: a level
    z_ref - (j + 1/2) dx is in the bed when its top face z_ref - j dx lies below the column's top
    plus the tolerance."""
    dx = lattice.dx
    z_ref = lattice.origin[2]
    first = np.ceil((z_ref - tops - lattice.tolerance) / dx).astype(np.int64)
    j = first[:, None] + np.arange(lattice.layers)[None, :]
    z = z_ref - (j + 0.5) * dx
    keep = z - 0.5 * dx >= lattice.floor_z - 1e-9 * dx
    n_col = np.repeat(np.arange(len(columns)), lattice.layers).reshape(j.shape)
    col = columns[n_col[keep]]
    pts = np.zeros((int(keep.sum()), 3))
    pts[:, 0] = lattice.origin[0] + (col[:, 0] + 0.5) * dx
    if lattice.dim == 3:
        pts[:, 1] = lattice.origin[1] + (col[:, 1] + 0.5) * dx
    pts[:, 2] = z[keep]
    return pts
