"""The bed as the fluid sees it: boundary particles under the resting grains' surface
(coupling/bed.py), through the CPU backend's loops."""
import math

import numpy as np
import pytest

from sphdem.backends import cpu
from sphdem.coupling.bed import (BedLattice, SurfaceHold, bed_particle_nodes, bed_surface,
                                 surface_top)
from sphdem.state import BED_WALL, FLUID

#: the grains' domain of these beds (a 1 m flume, 0.1 m high)
LO, HI = np.array([0.0, 0.0, 0.0]), np.array([1.0, 0.0, 0.1])


def _lattice(**kw):
    return BedLattice(origin=np.array([0.0, 0.0, 0.05]), dx=0.01, layers=2, floor_z=0.0,
                      tolerance=0.001, dim=2, **kw)


def _bed(pos, lattice, water=np.zeros((0, 3)), hold=None, time=0.0, radius=0.005):
    """(boundary points, the surface) of grains at `pos`, all resting, with `water` over it."""
    surface = bed_surface(cpu, lattice, lattice.columns(LO, HI), pos, np.full(len(pos), radius),
                          np.ones(len(pos), bool), time, hold)
    pts, _ = bed_particle_nodes(cpu, surface, water, np.full(len(water), FLUID, np.int8), 0)
    return pts, surface


def _tops_at(surface, pos):
    grid = surface.grid()
    return np.array([surface_top(x, y, grid) for x, y in pos[:, :2]])


def test_a_step_in_the_bed_is_closed_down_to_the_floor():
    # two columns: a full one (top 0.05) and an eroded one (top 0.012)
    pts, _ = _bed(np.array([[0.005, 0, 0.045], [0.015, 0, 0.007]]), _lattice())
    full = np.sort(pts[np.isclose(pts[:, 0], 0.005), 2])
    low = np.sort(pts[np.isclose(pts[:, 0], 0.015), 2])
    np.testing.assert_allclose(full, [0.005, 0.015, 0.025, 0.035, 0.045])
    np.testing.assert_allclose(low, [0.005])  # only the level whose top face is under 0.013
    assert pts[:, 2].min() > 0.0


def test_grains_outside_the_bed_range_make_no_boundary():
    pts, _ = _bed(np.array([[0.005, 0, 0.045], [0.5, 0, 0.045]]), _lattice(x_range=(0.0, 0.1)))
    assert len(pts) == 5 and np.allclose(pts[:, 0], 0.005)


def test_no_boundary_particle_on_top_of_water():
    pos = np.array([[0.005, 0, 0.045], [0.015, 0, 0.045]])
    pts, _ = _bed(pos, _lattice())
    water = np.array([[0.016, 0, 0.021]])  # inside the cell of the node (0.015, 0.025)
    kept, _ = _bed(pos, _lattice(), water)
    assert len(kept) == len(pts) - 1 == 9
    assert not np.any(np.isclose(kept[:, 0], 0.015) & np.isclose(kept[:, 2], 0.025))


def test_the_held_surface_descends_only_after_the_hold_and_rises_at_once():
    lattice = _lattice()
    columns = lattice.columns(LO, HI)
    high = np.array([[0.005, 0, 0.045], [0.015, 0, 0.045]])
    low = high.copy()
    low[1, 2] = 0.025  # column 1's top grain moved down by 2 cm
    hold = SurfaceHold(0.1, columns)

    def tops(pos, t, hold=hold):
        return _tops_at(_bed(pos, lattice, hold=hold, time=t)[1], high)

    np.testing.assert_allclose(tops(high, 0.0), [0.05, 0.05])
    np.testing.assert_allclose(tops(low, 0.02), [0.05, 0.05])  # lower since 0.02: held
    np.testing.assert_allclose(tops(low, 0.119), [0.05, 0.05])
    saved = hold.state()
    np.testing.assert_allclose(tops(low, 0.121), [0.05, 0.03])  # 0.101 s lower: it follows
    np.testing.assert_allclose(tops(high, 0.13), [0.05, 0.05])  # rising is immediate
    # back below, then up again before the hold ends: the clock starts again each time
    np.testing.assert_allclose(tops(low, 0.14), [0.05, 0.05])
    np.testing.assert_allclose(tops(high, 0.2), [0.05, 0.05])
    np.testing.assert_allclose(tops(low, 0.25), [0.05, 0.05])
    np.testing.assert_allclose(tops(low, 0.34), [0.05, 0.05])
    # a checkpoint's hold goes on where it was: lower since 0.02, followed after 0.12
    restored = SurfaceHold(0.1, columns)
    restored.restore(saved)
    np.testing.assert_allclose(tops(low, 0.121, restored), [0.05, 0.03])
    # a column whose grains have all gone is emptied after the hold too
    gone = high[:1]
    hold = SurfaceHold(0.1, columns)
    tops(high, 0.0, hold)
    assert np.isfinite(tops(gone, 0.05, hold)).all()
    emptied = tops(gone, 0.2, hold)
    assert np.isfinite(emptied[0]) and np.isneginf(emptied[1])


def _oracle(grain_pos, radius, resting, fluid_pos, lattice):
    """The bed's boundary points by brute force: every column's top from its grains, every
    level from that top down to the floor, dropped where its cell holds water; in column order
    (x, then y) and down each column."""
    dx, z_ref = lattice.dx, lattice.origin[2]

    def cell(p):
        iy = math.floor((p[1] - lattice.origin[1]) / dx) if lattice.dim == 3 else 0
        return (math.floor((p[0] - lattice.origin[0]) / dx), iy, math.floor((z_ref - p[2]) / dx))

    tops = {}
    for p, r, rest in zip(grain_pos, radius, resting):
        if rest and lattice.x_range[0] <= p[0] <= lattice.x_range[1]:
            column = cell(p)[:2]
            tops[column] = max(tops.get(column, -math.inf), p[2] + r)
    wet = {cell(p) for p in fluid_pos}
    points = []
    for (ix, iy), top in sorted(tops.items()):
        j = math.ceil((z_ref - top - lattice.tolerance) / dx)
        while z_ref - (j + 1) * dx >= lattice.floor_z - 1e-9 * dx:
            z = z_ref - (j + 0.5) * dx
            y = lattice.origin[1] + (iy + 0.5) * dx if lattice.dim == 3 else 0.0
            point = (lattice.origin[0] + (ix + 0.5) * dx, y, z)
            if cell(point) not in wet:
                points.append(point)
            j += 1
    return np.array(points).reshape(-1, 3)


def random_bed(dim, seed=3, grains=400, fluid=600):
    """Grains and water over a rough bed in a 0.2 m (x 0.012 m in 3D) box, some not resting."""
    rng = np.random.default_rng(seed)
    lo, hi = np.zeros(3), np.array([0.2, 0.012 if dim == 3 else 0.0, 0.1])
    grain_pos = rng.uniform(lo, hi * [1, 1, 0.55], (grains, 3))
    fluid_pos = rng.uniform(lo + [0, 0, 0.02], hi, (fluid, 3))
    radius = rng.uniform(0.001, 0.003, grains)
    resting = rng.random(grains) < 0.8
    kind = np.where(rng.random(fluid) < 0.9, FLUID, BED_WALL).astype(np.int8)
    lattice = BedLattice(origin=np.array([0.02, 0.0, 0.05]), dx=0.004, layers=3, floor_z=0.01,
                         tolerance=0.002, dim=dim, x_range=(0.02, 0.17))
    return lattice, (lo, hi), grain_pos, radius, resting, fluid_pos, kind


@pytest.mark.parametrize("dim", [2, 3])
def test_the_bed_points_match_a_brute_force_count(dim):
    lattice, (lo, hi), grain_pos, radius, resting, fluid_pos, kind = random_bed(dim)
    surface = bed_surface(cpu, lattice, lattice.columns(lo, hi), grain_pos, radius, resting)
    pts, pid = bed_particle_nodes(cpu, surface, fluid_pos, kind, 7)
    expected = _oracle(grain_pos, radius, resting, fluid_pos[kind == FLUID], lattice)
    assert len(expected) > 100 and len(expected) < len(
        _oracle(grain_pos, radius, resting, np.zeros((0, 3)), lattice))  # water took some
    np.testing.assert_allclose(pts, expected, rtol=0, atol=1e-12)
    np.testing.assert_array_equal(pid, 7 + np.arange(len(pts)))
