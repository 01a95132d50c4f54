"""The grains' Verlet list and the tangential history that lives on it.

Each grain has a row of partners within R_i + R_j + skin (found with the shared cell list), and
a tangential spring per partner. When the list is rebuilt (and the grains re-sorted by cell) the
springs of contacts that persist are carried over by the partners' stable ids, so no history is
lost; a spring is zeroed by the force loop as soon as its contact opens.
"""
import numpy as np
from numba import njit, prange

from ..neighbors import cell_sort, fill_neighbor_table


@njit(cache=True, parallel=True)
def partner_ids(table, counts, pid, out):
    """out[i, k] = the id of grain i's k-th partner, -1 past the row's count."""
    for i in prange(table.shape[0]):
        for k in range(out.shape[1]):
            out[i, k] = pid[table[i, k]] if k < counts[i] else -1


@njit(cache=True, parallel=True)
def transfer_history(order, new_table, new_counts, new_pid, old_partner_pid, old_counts,
                     old_shear, old_active, new_shear, new_active):
    """new_shear[i, k] = the old spring of the same pair, found by partner id (inactive if new).
    order[i] is the old index of the grain now at i."""
    for i in prange(new_table.shape[0]):
        old_row = order[i]
        for k in range(new_counts[i]):
            partner = new_pid[new_table[i, k]]
            new_active[i, k] = 0
            new_shear[i, k, 0] = 0.0  # the buffers are reused: no entry keeps an older value
            new_shear[i, k, 1] = 0.0
            new_shear[i, k, 2] = 0.0
            if old_row < 0:
                continue
            for m in range(old_counts[old_row]):
                if old_partner_pid[old_row, m] == partner:
                    if old_active[old_row, m]:
                        new_active[i, k] = 1
                        new_shear[i, k, 0] = old_shear[old_row, m, 0]
                        new_shear[i, k, 1] = old_shear[old_row, m, 1]
                        new_shear[i, k, 2] = old_shear[old_row, m, 2]
                    break


class ContactList:
    """Fixed-width partner table that grows (never truncates) and its tangential springs.
    Only the entries below a row's count hold a partner and a spring; the ones past it are
    left over from earlier builds (the arrays are reused) and are never read."""

    def __init__(self, capacity: int = 16):
        self.table = np.zeros((0, capacity), dtype=np.int32)
        self.counts = np.zeros(0, dtype=np.int32)
        self.shear = np.zeros((0, capacity, 3))
        self.active = np.zeros((0, capacity), dtype=np.uint8)  # the spring holds a value
        self.builds = 0
        # the arrays of the build before the last one, reused by the next build instead of
        # mapping fresh memory (about 0.88x the build time of the wall jet's 54,000 grains,
        # benchmarks/list_buffers_ab.py)
        self._spare = None
        self._spare_partners = None

    @property
    def capacity(self) -> int:
        return self.table.shape[1]

    def partner_pids(self, pid: np.ndarray, scratch: bool = False) -> np.ndarray:
        """Partner ids per row, -1 past each row's count. `scratch`: into a buffer that the
        next scratch call overwrites (for a rebuild, which reads it at once)."""
        spare = self._spare_partners
        if scratch and spare is not None and spare.shape == self.table.shape:
            out = spare
        else:
            out = np.empty(self.table.shape, dtype=np.int64)
            if scratch:
                self._spare_partners = out
        partner_ids(self.table, self.counts, pid, out)
        return out

    def _buffers(self, n: int, capacity: int):
        """(table, counts, shear, active) for a build: the spare set when it has the shape."""
        spare = self._spare
        self._spare = None
        if spare is not None and spare[0].shape == (n, capacity):
            return spare
        return (np.empty((n, capacity), dtype=np.int32), np.empty(n, dtype=np.int32),
                np.empty((n, capacity, 3)), np.empty((n, capacity), dtype=np.uint8))

    def sort_order(self, pos, cutoff, domain_lo, domain_hi, periodic, dim):
        """The cell grid and the permutation that sorts the grains by cell."""
        return cell_sort(pos, cutoff, domain_lo, domain_hi, periodic, dim)

    def build(self, pos, pid, grid, cell_start, cutoff, order_from_old, old_partner_pid,
              cell_order=None):
        """Rebuild for grains in their (new) order; order_from_old[i] = old index of i.
        old_partner_pid: partner_pids() taken before the reorder (rows in the old order).
        cell_order: the grain indices sorted by cell (default: the grains are sorted)."""
        n = len(pos)
        capacity = self.capacity
        sorted_identity = np.arange(n, dtype=np.int64) if cell_order is None else cell_order
        old_counts = self.counts
        old_shear = self.shear
        old_active = self.active
        while True:
            table, counts, shear, active = self._buffers(n, capacity)
            # writes every count, and every table entry below it
            largest = fill_neighbor_table(pos, pos, sorted_identity, cell_start, grid.origin,
                                          grid.cell_size, grid.shape, grid.box_length, cutoff,
                                          True, table, counts)
            if largest <= capacity:
                break
            capacity = int(largest * 1.25) + 2  # grow and rebuild: never truncate
        if old_partner_pid is not None and len(old_counts):
            transfer_history(order_from_old, table, counts, pid, old_partner_pid, old_counts,
                             old_shear, old_active, shear, active)
        else:
            shear[:] = 0.0
            active[:] = 0
        if len(old_counts) == n:
            self._spare = (self.table, self.counts, self.shear, self.active)
        self.table, self.counts, self.shear, self.active = table, counts, shear, active
        self.builds += 1

    def arrays(self, pid) -> dict:
        """For checkpoints: partners by id and their springs (copies: the list's buffers are
        reused by later builds)."""
        return {"partner_pid": self.partner_pids(pid), "counts": self.counts.copy(),
                "shear": self.shear.copy(), "active": self.active.copy()}
