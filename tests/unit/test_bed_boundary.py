"""The bed as the fluid sees it: boundary particles under the resting grains' surface."""
import numpy as np

from sphdem.coupling.bed import BedLattice, bed_boundary_points, bed_surface, clear_of_fluid


def _lattice(**kw):
    return BedLattice(origin=np.array([0.0, 0.0, 0.05]), dx=0.01, layers=2, floor_z=0.0,
                      tolerance=0.001, dim=2, **kw)


def test_a_step_in_the_bed_is_closed_down_to_the_floor():
    # two columns: a full one (top 0.05) and an eroded one (top 0.012)
    pos = np.array([[0.005, 0, 0.045], [0.015, 0, 0.007]])
    surface = bed_surface(pos, np.full(2, 0.005), np.ones(2, bool), _lattice())
    pts = bed_boundary_points(surface)
    full = np.sort(pts[np.isclose(pts[:, 0], 0.005), 2])
    low = np.sort(pts[np.isclose(pts[:, 0], 0.015), 2])
    np.testing.assert_allclose(full, [0.005, 0.015, 0.025, 0.035, 0.045])
    np.testing.assert_allclose(low, [0.005])  # only the level whose top face is under 0.013
    assert pts[:, 2].min() > 0.0


def test_grains_outside_the_bed_range_make_no_boundary():
    pos = np.array([[0.005, 0, 0.045], [0.5, 0, 0.045]])
    surface = bed_surface(pos, np.full(2, 0.005), np.ones(2, bool), _lattice(x_range=(0.0, 0.1)))
    pts = bed_boundary_points(surface)
    assert np.allclose(pts[:, 0], 0.005)


def test_no_boundary_particle_on_top_of_water():
    pos = np.array([[0.005, 0, 0.045], [0.015, 0, 0.045]])
    lattice = _lattice()
    pts = bed_boundary_points(bed_surface(pos, np.full(2, 0.005), np.ones(2, bool), lattice))
    water = np.array([[0.016, 0, 0.021]])  # inside the cell of the node (0.015, 0.025)
    kept = clear_of_fluid(pts, water, lattice)
    assert len(kept) == len(pts) - 1
    assert not np.any(np.isclose(kept[:, 0], 0.015) & np.isclose(kept[:, 2], 0.025))


def test_the_held_surface_descends_only_after_the_hold_and_rises_at_once():
    from sphdem.coupling.bed import SurfaceHold

    lattice = _lattice()
    radius = np.full(2, 0.005)
    high = np.array([[0.005, 0, 0.045], [0.015, 0, 0.045]])
    low = high.copy()
    low[1, 2] = 0.025  # column 1's top grain moved down by 2 cm
    hold = SurfaceHold(0.1)

    def tops(pos, t):
        return hold.apply(bed_surface(pos, radius, np.ones(2, bool), lattice), t).top_at(high)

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
    restored = SurfaceHold(0.1)
    restored.restore(saved)
    surface = bed_surface(low, radius, np.ones(2, bool), lattice)
    np.testing.assert_allclose(restored.apply(surface, 0.121).top_at(high), [0.05, 0.03])
    # a column whose grains have all gone is emptied after the hold too
    gone = high[:1]
    hold = SurfaceHold(0.1)
    hold.apply(bed_surface(high, radius, np.ones(2, bool), lattice), 0.0)
    kept = hold.apply(bed_surface(gone, radius[:1], np.ones(1, bool), lattice), 0.05)
    assert np.isfinite(kept.top_at(high)).all()
    hold.apply(bed_surface(gone, radius[:1], np.ones(1, bool), lattice), 0.05)
    emptied = hold.apply(bed_surface(gone, radius[:1], np.ones(1, bool), lattice), 0.2)
    assert np.isfinite(emptied.top_at(high)[0]) and np.isneginf(emptied.top_at(high)[1])
