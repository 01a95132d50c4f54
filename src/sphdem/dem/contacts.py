"""The grains' Verlet list (a half list) and the tangential history that lives on it.

Each pair of grains within R_i + R_j + skin is listed once, in the row of one of its two grains
(found with the shared cell list), with one tangential spring. Which row holds it follows the
slabs of `slab_layout`: the force loop visits the slabs in two colours, and a row only names
partners in its own slab or the next one, so two slabs of one colour never write the same grain
(no atomics, and each pair is evaluated once instead of twice).

When the list is rebuilt (and the grains re-sorted by cell) the springs of contacts that persist
are carried over by the partners' stable ids, from whichever row held them before (the holder
may change with the slabs; the spring is then negated), so no history is lost; a spring is
zeroed by the force loop as soon as its contact opens.
"""
from dataclasses import dataclass

import numpy as np
from numba import njit, prange

from ..neighbors import Pairs, cell_coordinate, counting_sort
from .params import ContactRows, SlabOrder

#: the fewest slabs around a periodic axis that two colours can share without a race (an even
#: count of at least 4: with 2 the next slab is also the previous one)
MIN_PERIODIC_SLABS = 4


@dataclass
class SlabLayout:
    """Slabs one cell (>= the list cutoff) thick across `axis`; the grains of slab s are
    grains[start[s]:start[s + 1]] (in cell order). `wrap`: the last slab's next is slab 0."""
    slab_of: np.ndarray
    grains: np.ndarray
    start: np.ndarray
    wrap: bool

    @property
    def count(self) -> int:
        return len(self.start) - 1

    def order(self) -> SlabOrder:
        return SlabOrder(self.grains, self.start)


def slab_layout(pos, grid, cell_order) -> SlabLayout:
    """The slabs across the axis with the most cells; cell_order: the grains' indices sorted by
    cell. Along a periodic axis with an odd cell count the last cell joins slab 0 (the count
    must be even for two colours); a periodic axis with fewer than MIN_PERIODIC_SLABS slabs
    gives one slab, which the force loop then takes on one thread. The grains are re-sorted in
    memory in the layout's order (`grains`), so that a slab is a contiguous block: visiting the
    slabs in the order of the cells instead (other slabs in between) was 1.4x slower on one
    thread (3D bed, 44k grains)."""
    counts = [int(grid.shape[a]) - (int(grid.shape[a]) % 2 if grid.box_length[a] > 0 else 0)
              for a in range(3)]
    axis = int(np.argmax(counts))
    periodic = grid.box_length[axis] > 0.0
    n_slabs = counts[axis]
    if periodic and n_slabs < MIN_PERIODIC_SLABS:
        n_slabs = 1
    slab_of = np.empty(len(pos), dtype=np.int32)
    slab_indices(pos, axis, grid.origin[axis], grid.cell_size, int(grid.shape[axis]),
                 grid.box_length[axis], max(n_slabs, 1), slab_of)
    order, start = counting_sort(slab_of[cell_order].astype(np.int64), max(n_slabs, 1))
    return SlabLayout(slab_of, cell_order[order], start, bool(periodic and n_slabs > 1))


@njit(cache=True, inline="always")
def row_holds_marked(i, table, counts, marked):
    """Whether row i of the half list holds a marked grain: i itself or one of its partners."""
    if marked[i] != 0:
        return True
    for k in range(counts[i]):
        if marked[table[i, k]] != 0:
            return True
    return False


@njit(cache=True)
def rows_with_marked(slab_grains, slab_start, table, counts, marked, out_grains, out_start):
    """The rows of the half list (slab by slab, in the list's order) that hold a marked grain
    (row_holds_marked). Returns their count; out_start[s] is where slab s begins in
    out_grains."""
    taken = 0
    for slab in range(slab_start.shape[0] - 1):
        out_start[slab] = taken
        for a in range(slab_start[slab], slab_start[slab + 1]):
            i = slab_grains[a]
            if row_holds_marked(i, table, counts, marked):
                out_grains[taken] = i
                taken += 1
    out_start[slab_start.shape[0] - 1] = taken
    return taken


def in_two_colours(slab_pass, slabs, *args) -> None:
    """Runs slab_pass(colour, slabs.order(), *args) for colour 0, then colour 1: a pass over the
    half list that writes both grains of a pair visits the slabs of one colour at a time (module
    docstring). slabs: a SlabLayout or SlabRows."""
    order = slabs.order()
    for colour in (0, 1):
        slab_pass(colour, order, *args)


@dataclass
class SlabRows:
    """A part of the list's SlabLayout (the rows a pass visits): the rows grains[start[s]:
    start[s + 1]] of slab s; drivers.add_grain_contacts reads .grains and .start."""
    grains: np.ndarray
    start: np.ndarray

    def order(self) -> SlabOrder:
        return SlabOrder(self.grains, self.start)


def marked_slab_rows(slabs, table, counts, marked) -> SlabRows:
    """The CPU backend's slab_rows: the rows of `slabs` that hold a grain marked nonzero
    (rows_with_marked)."""
    out_grains = np.empty_like(slabs.grains)
    start = np.empty_like(slabs.start)
    taken = rows_with_marked(slabs.grains, slabs.start, table, counts, marked, out_grains, start)
    return SlabRows(out_grains[:taken], start)


@njit(cache=True, inline="always")
def slab_index(pos, i, axis, origin, cell_size, n_cells, periodic_length, n_slabs):
    """The slab of grain i: its cell coordinate along `axis`, modulo n_slabs."""
    return cell_coordinate(pos[i, axis], origin, cell_size, n_cells, periodic_length) % n_slabs


@njit(cache=True, parallel=True)
def slab_indices(pos, axis, origin, cell_size, n_cells, periodic_length, n_slabs, out):
    """out[i] = the slab of grain i (slab_index)."""
    for i in prange(pos.shape[0]):
        out[i] = slab_index(pos, i, axis, origin, cell_size, n_cells, periodic_length, n_slabs)


@njit(cache=True, inline="always")
def half_row(i, full_table, full_counts, slab_of, n_slabs, wrap, table):
    """Row i of the half list: the partners j of its full row in the next slab, or in its own
    slab with j > i (every pair once), written to table[i] up to its width; returns their
    count (the caller grows the table past the largest)."""
    width = table.shape[1]
    own = slab_of[i]
    following = own + 1
    if wrap and following == n_slabs:
        following = 0
    kept = 0
    for k in range(full_counts[i]):
        j = full_table[i, k]
        other = slab_of[j]
        if other == following or (other == own and j > i):
            if kept < width:
                table[i, kept] = j
            kept += 1
    return kept


@njit(cache=True, parallel=True)
def keep_half(full_table, full_counts, slab_of, n_slabs, wrap, table, counts):
    """The half list's rows (half_row) and their true counts; returns the largest count."""
    for i in prange(full_table.shape[0]):
        counts[i] = half_row(i, full_table, full_counts, slab_of, n_slabs, wrap, table)
    largest = 0
    for i in range(counts.shape[0]):
        largest = max(largest, counts[i])
    return largest


@njit(cache=True, inline="always")
def partner_id(i, k, table, counts, pid):
    """The id of grain i's k-th partner, -1 past the row's count."""
    return pid[table[i, k]] if k < counts[i] else -1


@njit(cache=True, parallel=True)
def partner_ids(table, counts, pid, out):
    """out[i, k] = partner_id(i, k)."""
    for i in prange(table.shape[0]):
        for k in range(out.shape[1]):
            out[i, k] = partner_id(i, k, table, counts, pid)


@njit(cache=True, inline="always")
def carried_spring(i, k, order, new_pid, new_table, old_partner_pid, old_counts, old_shear,
                   old_active):
    """The spring the new entry (i, k) carries over: (active, sx, sy, sz), the old spring of
    the same pair found by partner id in i's old row, or else in the partner's old row
    (negated: that row saw the pair from the other side); inactive and zero if neither held
    it. order[i] is the old row of the grain now at i (-1: none); old_*: the old rows
    (params.ContactRows, whose table holds the partners' ids), as arrays: read through the
    bundle inside the body, transfer_history took 3.2x as long (session 26)."""
    old_row = order[i]
    if old_row < 0:
        return 0, 0.0, 0.0, 0.0
    j = new_table[i, k]
    partner = new_pid[j]
    for m in range(old_counts[old_row]):
        if old_partner_pid[old_row, m] == partner:
            if old_active[old_row, m]:
                return (1, 1.0 * old_shear[old_row, m, 0], 1.0 * old_shear[old_row, m, 1],
                        1.0 * old_shear[old_row, m, 2])
            return 0, 0.0, 0.0, 0.0
    partner_row = order[j]
    if partner_row < 0:
        return 0, 0.0, 0.0, 0.0
    for m in range(old_counts[partner_row]):
        if old_partner_pid[partner_row, m] == new_pid[i]:
            if old_active[partner_row, m]:
                return (1, -1.0 * old_shear[partner_row, m, 0],
                        -1.0 * old_shear[partner_row, m, 1], -1.0 * old_shear[partner_row, m, 2])
            return 0, 0.0, 0.0, 0.0
    return 0, 0.0, 0.0, 0.0


@njit(cache=True, parallel=True)
def transfer_history(order, new_pid, old, new):
    """new.shear[i, k] and new.active[i, k]: carried_spring of every new entry (every entry
    below a row's count is written: the buffers are reused, so none keeps an older value).
    old, new: params.ContactRows; old.table holds the partners' ids, new.table their rows."""
    old_partner_pid, old_counts = old.table, old.counts
    old_shear, old_active = old.shear, old.active
    new_table, new_counts, new_shear, new_active = new.table, new.counts, new.shear, new.active
    for i in prange(new_table.shape[0]):
        for k in range(new_counts[i]):
            active, sx, sy, sz = carried_spring(i, k, order, new_pid, new_table,
                                                old_partner_pid, old_counts, old_shear,
                                                old_active)
            new_active[i, k] = active
            new_shear[i, k, 0] = sx
            new_shear[i, k, 1] = sy
            new_shear[i, k, 2] = sz


class ContactList:
    """Fixed-width half partner table that grows (never truncates) and its tangential springs.
    Only the entries below a row's count hold a partner and a spring; the ones past it are
    left over from earlier builds (the arrays are reused) and are never read."""

    def __init__(self, backend, capacity: int = 8):
        """backend: the module of run.backend whose loops build the list (backends/)."""
        self.backend = backend
        self.table = np.zeros((0, capacity), dtype=np.int32)
        self.counts = np.zeros(0, dtype=np.int32)
        self.shear = np.zeros((0, capacity, 3))
        self.active = np.zeros((0, capacity), dtype=np.uint8)  # the spring holds a value
        self.slabs = None  # SlabLayout of the last build
        self.builds = 0
        self.full_width = 2 * capacity  # of the full rows the half rows are taken from
        self._full = None  # the full rows' scratch table and counts, kept between builds

    @property
    def capacity(self) -> int:
        return self.table.shape[1]

    def rows(self) -> ContactRows:
        return ContactRows(self.table, self.counts, self.shear, self.active)

    def partner_pids(self, pid: np.ndarray) -> np.ndarray:
        """Partner ids per row, -1 past each row's count (int32: they are taken at every build,
        next to both lists' springs, and count in the step's peak memory)."""
        out = self.backend.empty(self.table.shape, np.int32)
        self.backend.partner_ids(self.table, self.counts, pid, out)
        return out

    def spring(self, pid: np.ndarray, a: int, b: int):
        """The spring of the pair of grain ids (a, b) as seen from a (zeros if not listed), and
        whether it is active (an inactive entry's spring means nothing)."""
        self.backend.to_host()  # the list, where a device built it
        index = {int(p): i for i, p in enumerate(pid)}
        for row, other, sign in ((index[a], b, 1.0), (index[b], a, -1.0)):
            for k in range(self.counts[row]):
                if pid[self.table[row, k]] == other:
                    return sign * self.shear[row, k].copy(), bool(self.active[row, k])
        return np.zeros(3), False

    def _buffers(self, n: int, capacity: int):
        """(table, counts, shear, active) for a build, made by the backend (a device makes
        them in its own memory). Fresh arrays: keeping the last build's for reuse (0.88x the
        build time of the wall jet's 54,000 grains with the full list, measured in session 6)
        doubled the springs' memory between builds."""
        empty = self.backend.empty
        return (empty((n, capacity), np.int32), empty(n, np.int32), empty((n, capacity, 3),
                                                                           np.float64),
                empty((n, capacity), np.uint8))

    def _full_rows(self, pos, grid, cell_start, cutoff, cell_order):
        """Every grain's partners (both directions) into the scratch table, grown to fit."""
        n = len(pos)
        while True:
            if self._full is None or self._full[0].shape != (n, self.full_width):
                self._full = (self.backend.empty((n, self.full_width), np.int32),
                              self.backend.empty(n, np.int32))
            table, counts = self._full
            # writes every count, and every table entry below it
            largest = self.backend.fill_neighbor_table(
                pos, pos, grid.sorted_cells(cell_order, cell_start), cutoff, True,
                Pairs(table, counts))
            if largest <= self.full_width:
                return table, counts
            self.full_width = int(largest * 1.25) + 2  # grow and rebuild: never truncate

    def sort_order(self, pos, cutoff, domain_lo, domain_hi, periodic, dim):
        """The cell grid and the permutation that sorts the grains by cell."""
        return self.backend.cell_sort(pos, cutoff, domain_lo, domain_hi, periodic, dim)

    def build(self, pos, pid, grid, cell_start, cutoff, order_from_old, old_partner_pid,
              cell_order=None):
        """Rebuild for grains in their (new) order; order_from_old[i] = old index of i.
        old_partner_pid: partner_pids() taken before the reorder (rows in the old order).
        cell_order: the grain indices sorted by cell (default: the grains are sorted)."""
        n = len(pos)
        capacity = self.capacity
        cell_order = np.arange(n, dtype=np.int64) if cell_order is None else cell_order
        old_counts = self.counts
        old_shear = self.shear
        old_active = self.active
        self.table = np.empty((0, capacity), dtype=np.int32)  # the old partners are not read
        full_table, full_counts = self._full_rows(pos, grid, cell_start, cutoff, cell_order)
        slabs = self.backend.slab_layout(pos, grid, cell_order)
        while True:
            table, counts, shear, active = self._buffers(n, capacity)
            largest = self.backend.keep_half(full_table, full_counts, slabs.slab_of, slabs.count,
                                             slabs.wrap, table, counts)
            if largest <= capacity:
                break
            # a regrow repeats only keep_half (the full rows are there): grow to fit, and
            # a little more, since every entry of the width costs its spring's memory
            capacity = largest + 1
        if old_partner_pid is not None and len(old_counts):
            old_rows = ContactRows(old_partner_pid, old_counts, old_shear, old_active)
            self.backend.transfer_history(order_from_old, pid, old_rows,
                                          ContactRows(table, counts, shear, active))
        else:  # no history (the first build): host arrays of zeros
            shear = np.zeros(shear.shape)
            active = np.zeros(active.shape, dtype=np.uint8)
        self.table, self.counts, self.shear, self.active = table, counts, shear, active
        self.slabs = slabs
        self.builds += 1

    def arrays(self, pid) -> dict:
        """For checkpoints: partners by id and their springs (copies: the list's buffers are
        reused by later builds). The entries past a row's count are zero (the buffers hold
        whatever np.empty gave there), so that two runs of one case write the same arrays."""
        self.backend.to_host()  # the list, where a device built it
        shear, active = self.shear.copy(), self.active.copy()
        past = np.arange(self.capacity)[None, :] >= self.counts[:, None]
        shear[past] = 0.0
        active[past] = 0
        return {"partner_pid": self.partner_pids(pid), "counts": self.counts.copy(),
                "shear": shear, "active": active}
