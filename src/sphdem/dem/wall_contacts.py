"""Contacts of the grains with the plane walls, and their tangential springs.

A grain has a row of wall springs only while it lies near a wall: at each Verlet-list build, and
again whenever a moving wall (the gate) could have closed the gap, every grain is tested against
every wall with the skin as margin. The grains within it get a row (spring, contact age and a
near flag per wall); the others hold none (row -1), and the contacts they had are closed. In the
wall jet's bed about 1 grain in 100 has a row (488 marked pairs among 54,249 grains
and 7 walls, session 5), so the springs take a few bytes per grain instead
of 7 walls x 4 doubles. Only the flagged (grain, wall) pairs are visited by the force loop.

Between two markings no contact can be missed: a grain travels at most `grain_travel` and a wall
at most `wall_travel` (both tracked), and the markings are renewed before their sum reaches the
margin. Checkpoints and cached beds keep the dense form, one spring per grain and wall
(`dense`, `set_dense`).
"""
import math

import numpy as np
from numba import njit, prange

from ..state import FIXED_GRAIN
from .contact import (contact_point_velocity, contact_torque, hertz_mindlin,
                      linear_spring_dashpot, rolling_resistance)
from ..geometry import inside_box, plane_projection
from .params import ALL_PAIRS, WallRows

#: the row of a grain near no wall
NO_ROW = -1


@njit(cache=True, inline="always")
def finite_plane_contact(px, py, pz, radius, point, normal, lo, hi):
    """(normal, overlap) of a sphere at p against a plane wall through `point` with the unit
    `normal` (towards the grains), limited to the box [lo, hi]. Where the sphere's projection on
    the plane lies in the box, the contact is planar: overlap = radius - gap. Beyond the box it
    touches the wall's edge: the nearest point q of the limited plane (the projection clipped
    to the box), normal (p - q) / |p - q|, overlap = radius - |p - q|. Without the edge, a
    sphere at a corner of two limited walls (the sand pit's rim) met the second wall only once
    its projection entered that wall's box, already overlapping by most of its radius, and was
    shot out at metres per second. A return overlap <= 0 means no contact."""
    gap, cx, cy, cz = plane_projection(px, py, pz, point, normal)
    if inside_box(cx, cy, cz, lo, hi):
        return normal[0], normal[1], normal[2], radius - gap
    dx = px - min(max(cx, lo[0]), hi[0])
    dy = py - min(max(cy, lo[1]), hi[1])
    dz = pz - min(max(cz, lo[2]), hi[2])
    dist = math.sqrt(dx * dx + dy * dy + dz * dz)
    if dist == 0.0 or dist >= radius:
        return normal[0], normal[1], normal[2], 0.0
    return dx / dist, dy / dist, dz / dist, radius - dist


@njit(cache=True)
def wall_overlaps(pos, radius, wall_point, wall_normal, wall_lo, wall_hi):
    """The overlap of every grain with every wall (finite_plane_contact), shape (n, walls)."""
    out = np.zeros((pos.shape[0], wall_point.shape[0]))
    for i in range(pos.shape[0]):
        for w in range(wall_point.shape[0]):
            out[i, w] = finite_plane_contact(pos[i, 0], pos[i, 1], pos[i, 2], radius[i],
                                             wall_point[w], wall_normal[w], wall_lo[w],
                                             wall_hi[w])[3]
    return out


@njit(cache=True, inline="always")
def wall_is_near(pos, i, radius, margin, walls, w):
    """Grain i lies within `margin` of wall w (its sphere grown by the margin touches it);
    walls: params.WallArrays."""
    return finite_plane_contact(pos[i, 0], pos[i, 1], pos[i, 2], radius[i] + margin,
                                walls.point[w], walls.normal[w], walls.lo[w], walls.hi[w])[3] > 0.0


@njit(cache=True, parallel=True)
def count_near_walls(pos, radius, walls, margin, near_count):
    """near_count[i]: the walls grain i lies within `margin` of."""
    for i in prange(pos.shape[0]):
        found = 0
        for w in range(walls.point.shape[0]):
            if wall_is_near(pos, i, radius, margin, walls, w):
                found += 1
        near_count[i] = found


@njit(cache=True, inline="always")
def carried_wall_pair(i, w, pos, radius, walls, margin, before, after, old):
    """Grain i and wall w at a marking (old row `before`, new row `after`; NO_ROW: none):
    (near, carried, age, sx, sy, sz, closed_age): whether the pair is near now, and if it was
    near before too, the age and spring it keeps; closed_age > 0 where a contact of the old
    rows ends because the pair is no longer near (its duration). old: params.WallRows (its
    near is not read)."""
    near = after != NO_ROW and wall_is_near(pos, i, radius, margin, walls, w)
    if before == NO_ROW:
        return near, False, 0.0, 0.0, 0.0, 0.0, 0.0
    if near:
        return (True, True, old.age[before, w], old.shear[before, w, 0],
                old.shear[before, w, 1], old.shear[before, w, 2], 0.0)
    return False, False, 0.0, 0.0, 0.0, 0.0, old.age[before, w]


@njit(cache=True, parallel=True)
def carry_wall_springs(pos, radius, walls, margin, old, new, last_contact_duration):
    """The new rows (new.row, from count_near_walls), written whole: each near pair keeps its
    spring and age from the old rows (zero where nothing is carried, so the new rows need no
    zeroing first); a contact on a pair no longer near is closed (its duration recorded):
    carried_wall_pair. old, new: params.WallRows (old.near is not read)."""
    old_row = old.row
    new_row, new_shear, new_age, new_near = new.row, new.shear, new.age, new.near
    for i in prange(pos.shape[0]):
        before = old_row[i]
        after = new_row[i]
        for w in range(walls.point.shape[0]):
            near, carried, age, sx, sy, sz, closed_age = carried_wall_pair(
                i, w, pos, radius, walls, margin, before, after, old)
            if after != NO_ROW:
                new_near[after, w] = near
                new_age[after, w] = age
                new_shear[after, w, 0] = sx
                new_shear[after, w, 1] = sy
                new_shear[after, w, 2] = sz
            if not carried and closed_age > 0.0:
                last_contact_duration[i] = closed_age


@njit(cache=True, inline="always")
def close_wall_contact(i, row, w, wall_shear, wall_contact_age, last_contact_duration):
    """Grain i (wall row `row`) has left wall w: its contact time is recorded and its spring
    dropped."""
    if wall_contact_age[row, w] > 0.0:
        last_contact_duration[i] = wall_contact_age[row, w]
    wall_contact_age[row, w] = 0.0
    wall_shear[row, w, 0] = 0.0
    wall_shear[row, w, 1] = 0.0
    wall_shear[row, w, 2] = 0.0


@njit(inline="always")
def wall_contact_pass(grains, walls, wall_rows, last_contact_duration, dt, prm, contact_law,
                      tallies, selection):
    """Adds the contacts (by `contact_law`, R* = R_i) of every grain with the plane walls it
    may touch (its row of wall_rows.near, from carry_wall_springs). A wall is the plane through
    its point with the unit normal (pointing into the grains' side), limited to the box
    [lo, hi] (a gate, the rim of a pit), with its edges (finite_plane_contact). walls:
    WallArrays; wall_rows: WallRows; tallies: ContactTallies; selection: PairSelection (a grain
    of another step class is skipped). Inlined into one parallel loop
    per contact law (WALL_PASSES; drivers.GRAIN_PASSES says why)."""
    pos, vel, omega, radius, mass, inertia, kind = (grains.pos, grains.vel, grains.omega,
                                                    grains.radius, grains.mass, grains.inertia,
                                                    grains.kind)
    force, torque, energy = grains.force, grains.torque, grains.elastic_energy
    wall_point, wall_normal, wall_velocity = walls.point, walls.normal, walls.velocity
    wall_lo, wall_hi = walls.lo, walls.hi
    wall_row, near_wall = wall_rows.row, wall_rows.near
    wall_shear, wall_contact_age = wall_rows.shear, wall_rows.age
    contacts, sliding = tallies.contacts, tallies.sliding
    n_walls = wall_point.shape[0]
    for i in prange(pos.shape[0]):
        row = wall_row[i]
        if row == NO_ROW or kind[i] == FIXED_GRAIN:
            continue
        if selection.wanted != ALL_PAIRS and selection.step_class[i] != selection.wanted:
            continue
        r_i = radius[i]
        for w in range(n_walls):
            if not near_wall[row, w]:
                continue
            nx, ny, nz, overlap = finite_plane_contact(
                pos[i, 0], pos[i, 1], pos[i, 2], r_i, wall_point[w], wall_normal[w], wall_lo[w],
                wall_hi[w])
            if overlap <= 0.0 or overlap >= 2.0 * r_i:
                close_wall_contact(i, row, w, wall_shear, wall_contact_age, last_contact_duration)
                continue
            wall_contact_age[row, w] += dt
            contacts[i] += 1
            rvx, rvy, rvz = contact_point_velocity(
                nx, ny, nz, vel[i, 0] - wall_velocity[w, 0], vel[i, 1] - wall_velocity[w, 1],
                vel[i, 2] - wall_velocity[w, 2], r_i * omega[i, 0], r_i * omega[i, 1],
                r_i * omega[i, 2])
            cfx, cfy, cfz, sx, sy, sz, fn, e_pair, slides = contact_law(
                nx, ny, nz, overlap, rvx, rvy, rvz, wall_shear[row, w, 0], wall_shear[row, w, 1],
                wall_shear[row, w, 2], dt, mass[i], r_i, True, prm)
            wall_shear[row, w, 0] = sx
            wall_shear[row, w, 1] = sy
            wall_shear[row, w, 2] = sz
            sliding[i] += slides
            force[i, 0] += cfx
            force[i, 1] += cfy
            force[i, 2] += cfz
            ctx, cty, ctz = contact_torque(r_i, nx, ny, nz, cfx - fn * nx, cfy - fn * ny,
                                           cfz - fn * nz)
            rtx, rty, rtz = rolling_resistance(omega[i, 0], omega[i, 1], omega[i, 2], fn, r_i,
                                               inertia[i], dt, prm)
            torque[i, 0] += ctx + rtx
            torque[i, 1] += cty + rty
            torque[i, 2] += ctz + rtz
            energy[i] += e_pair


@njit(cache=True, parallel=True)
def linear_wall_pass(grains, walls, wall_rows, last_contact_duration, dt, prm, tallies,
                     selection):
    """wall_contact_pass compiled for the linear spring-dashpot."""
    wall_contact_pass(grains, walls, wall_rows, last_contact_duration, dt, prm,
                      linear_spring_dashpot, tallies, selection)


@njit(cache=True, parallel=True)
def hertz_mindlin_wall_pass(grains, walls, wall_rows, last_contact_duration, dt, prm, tallies,
                            selection):
    """wall_contact_pass compiled for Hertz-Mindlin."""
    wall_contact_pass(grains, walls, wall_rows, last_contact_duration, dt, prm, hertz_mindlin,
                      tallies, selection)


#: contact law -> the wall pass compiled for it
WALL_PASSES = {linear_spring_dashpot: linear_wall_pass, hertz_mindlin: hertz_mindlin_wall_pass}


def wall_contact_forces(grains, walls, wall_rows, last_contact_duration, dt, prm, contact_law,
                        tallies, selection):
    """Adds the contacts with the walls of the grains of `selection` (PairSelection;
    drivers.EVERY_PAIR: all) by the wall pass of `contact_law`."""
    WALL_PASSES[contact_law](grains, walls, wall_rows, last_contact_duration, dt, prm, tallies,
                             selection)


class WallContacts:
    """The wall springs of the grains near a wall (module docstring). `row` is per grain and is
    re-sorted with the grains; the rows themselves stay where they are."""

    def rows(self) -> WallRows:
        return WallRows(self.row, self.near, self.shear, self.age)

    def __init__(self, n_grains: int, n_walls: int, backend):
        """backend: the module of run.backend whose loops mark the rows (backends/)."""
        self.backend = backend
        self.n_walls = n_walls
        self.row = np.full(n_grains, NO_ROW, dtype=np.int32)
        self.shear = np.zeros((0, n_walls, 3))
        self.age = np.zeros((0, n_walls))
        self.near = np.zeros((0, n_walls), dtype=np.bool_)
        self.grain_travel = 0.0  # the farthest a grain may have moved since the marking
        self.wall_point_at_mark = np.zeros((0, 3))
        self.markings = 0

    def fits(self, n_grains: int, n_walls: int) -> bool:
        """Made for this many grains and walls (not for grains or walls since replaced)."""
        return self.n_walls == n_walls and len(self.row) == n_grains

    def mark(self, pos, radius, walls, margin: float, last_contact_duration) -> None:
        """Rows for the grains within `margin` of a wall, with the springs they held."""
        # every buffer is written whole by the loops (in a device's memory there)
        empty = self.backend.empty
        near_count = empty((len(pos),), np.int32)
        bundle = walls.arrays()
        self.backend.count_near_walls(pos, radius, bundle, margin, near_count)
        has_row = self.backend.nonzero_rows(near_count)
        new_row = empty((len(pos),), np.int32)
        # rows 0, 1, ... for the grains near a wall, NO_ROW for the others
        self.backend.number_rows(new_row, has_row)
        rows = len(has_row)
        del near_count, has_row
        shear = empty((rows, self.n_walls, 3), np.float64)
        age = empty((rows, self.n_walls), np.float64)
        near = empty((rows, self.n_walls), np.bool_)
        self.backend.carry_wall_springs(pos, radius, bundle, margin, self.rows(),
                                        WallRows(new_row, near, shear, age),
                                        last_contact_duration)
        self.row, self.shear, self.age, self.near = new_row, shear, age, near
        self.grain_travel = 0.0
        self.wall_point_at_mark = walls.point.copy()
        self.markings += 1

    def stale(self, walls, margin: float) -> bool:
        """A grain and a moving wall may together have closed the margin since the marking."""
        if not walls.motions:
            return self.grain_travel >= margin
        moved = walls.point - self.wall_point_at_mark
        wall_travel = float(np.sqrt(np.einsum("ij,ij->i", moved, moved)).max(initial=0.0))
        return self.grain_travel + wall_travel >= margin

    def reorder(self, order, take) -> None:
        """The grains re-sorted by `order`: each grain's row of springs follows it (take: the
        backend's)."""
        self.row = take(self.row, order)

    def dense(self):
        """(shear (n, walls, 3), contact age (n, walls)): the checkpoints' form (the rows
        brought to the host first: a device marks them)."""
        self.backend.to_host()
        shear = np.zeros((len(self.row), self.n_walls, 3))
        age = np.zeros((len(self.row), self.n_walls))
        held = self.row != NO_ROW
        shear[held] = self.shear[self.row[held]]
        age[held] = self.age[self.row[held]]
        return shear, age

    def set_dense(self, shear, age) -> None:
        """Rows for the grains that hold a spring in the dense form; the next marking keeps
        those that are near their wall."""
        held = (age > 0.0).any(axis=1) | (shear != 0.0).any(axis=(1, 2))
        self.row = np.full(len(age), NO_ROW, dtype=np.int32)
        self.row[held] = np.arange(int(held.sum()), dtype=np.int32)
        self.shear = np.ascontiguousarray(shear[held])
        self.age = np.ascontiguousarray(age[held])
        self.near = np.ones(self.age.shape, dtype=np.bool_)

    @property
    def marked_fraction(self) -> float:
        """The share of (grain, wall) pairs visited by the force loop (the state brought to
        the host first)."""
        self.backend.to_host()
        return float(self.near.sum()) / max(len(self.row) * self.n_walls, 1)
