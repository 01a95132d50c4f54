"""Lattice builders: particles on a square (2D, x-z plane) or cubic (3D) lattice."""
import numpy as np


def fill_box(lo, hi, dx, dim):
    """Cell-centred lattice points filling the box [lo, hi): each particle stands for a
    cube (square) of side dx. lo, hi are (x, y, z); y is ignored in 2D."""
    axes = [0, 2] if dim == 2 else [0, 1, 2]
    ranges = []
    for a in axes:
        n = int(round((hi[a] - lo[a]) / dx))
        ranges.append(lo[a] + dx * (0.5 + np.arange(max(n, 0))))
    grid = np.meshgrid(*ranges, indexing="ij")
    pts = np.zeros((grid[0].size, 3))
    for k, a in enumerate(axes):
        pts[:, a] = grid[k].ravel()
    return pts


def inside_box(pts, lo, hi, dim, tol=1e-12):
    axes = [0, 2] if dim == 2 else [0, 1, 2]
    mask = np.ones(len(pts), dtype=bool)
    for a in axes:
        mask &= (pts[:, a] > lo[a] + tol) & (pts[:, a] < hi[a] - tol)
    return mask


def shell(inner_lo, inner_hi, thickness, dx, dim, open_top=True):
    """Boundary particles of thickness `thickness` around the box [inner_lo, inner_hi):
    the floor, the side walls and (unless open_top) the lid."""
    lo = np.array(inner_lo, dtype=float)
    hi = np.array(inner_hi, dtype=float)
    outer_lo = lo - thickness
    outer_hi = hi + thickness
    if dim == 2:
        outer_lo[1], outer_hi[1] = lo[1], hi[1]
    if open_top:
        outer_hi[2] = hi[2]
    pts = fill_box(outer_lo, outer_hi, dx, dim)
    cavity_hi = hi.copy()
    if open_top:
        cavity_hi[2] = hi[2] + 1.0  # the cavity is open upwards
    return pts[~inside_box(pts, lo, cavity_hi, dim)]
