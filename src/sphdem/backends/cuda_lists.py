"""The grains' list builds on the CUDA backend (dem/contacts.ContactList.build and
dem/wall_contacts.WallContacts.mark): the slabs, the half list and the springs carried to it,
the wall rows and theirs, and the rows a partial pass visits (slab_rows), one thread per grain
or row, over the CPU loops' row bodies (dem/contacts.py: slab_index, half_row, partner_id,
carried_spring, row_holds_marked; dem/wall_contacts.py: wall_is_near, carried_wall_pair).

The slabs' counting sort is the cell sort's (backends/cuda_sort.sorted_by_key), so the layout
equals the CPU's exactly; its n_slabs + 1 starts come back to the host, where the contact passes
read the visited range. The re-sort of the grains in memory (every RESORT_EVERY-th build,
dem/system.py) is the backend's `take` (backends/cuda_sort.py). The rows of a partial pass are flagged by
row_holds_marked, their places given by the flags' scan (cuda_sort.inclusive_scan) and compacted
in the list's order, so they equal the CPU's rows_with_marked exactly; the n_slabs + 1 starts
come back to the host.
"""
import numpy as np

from ..dem.contacts import (MIN_PERIODIC_SLABS, SlabLayout, SlabRows, carried_spring,
                            half_row, partner_id, row_holds_marked, slab_index)
from ..dem.wall_contacts import NO_ROW, carried_wall_pair, wall_is_near
from .cuda_sort import gathered, inclusive_scan, sorted_by_key
from .device import THREADS_PER_BLOCK, DeviceMirror, blocks, cuda_module, device_body

cuda = cuda_module()

_slab_index = device_body(slab_index)
_half_row = device_body(half_row)
_partner_id = device_body(partner_id)
_carried_spring = device_body(carried_spring)
_wall_is_near = device_body(wall_is_near)
_carried_wall_pair = device_body(carried_wall_pair)
_row_holds_marked = device_body(row_holds_marked)

#: the interface names these kernels implement (backends/cpu.py documents them)
KERNEL_NAMES = ["slab_layout", "keep_half", "partner_ids", "transfer_history",
                "count_near_walls", "carry_wall_springs", "slab_rows"]


@cuda.jit
def _slab_kernel(pos, axis, origin, cell_size, n_cells, periodic_length, n_slabs, cell_order,
                 slab_of, keys):
    """slab_of[i]: grain i's slab; keys[s]: the slab of the s-th grain in cell order."""
    i = cuda.grid(1)
    if i < pos.shape[0]:
        slab_of[i] = _slab_index(pos, i, axis, origin, cell_size, n_cells, periodic_length,
                                 n_slabs)
        keys[i] = _slab_index(pos, cell_order[i], axis, origin, cell_size, n_cells,
                              periodic_length, n_slabs)


@cuda.jit
def _half_kernel(full_table, full_counts, slab_of, n_slabs, wrap, table, counts, largest):
    i = cuda.grid(1)
    if i < full_table.shape[0]:
        kept = _half_row(i, full_table, full_counts, slab_of, n_slabs, wrap, table)
        counts[i] = kept
        cuda.atomic.max(largest, 0, kept)


@cuda.jit
def _partner_kernel(table, counts, pid, out):
    i = cuda.grid(1)
    if i < table.shape[0]:
        for k in range(out.shape[1]):
            out[i, k] = _partner_id(i, k, table, counts, pid)


@cuda.jit
def _carry_kernel(order, new_pid, old, new):
    i = cuda.grid(1)
    if i < new.table.shape[0]:
        for k in range(new.counts[i]):
            active, sx, sy, sz = _carried_spring(i, k, order, new_pid, new.table, old.table,
                                                 old.counts, old.shear, old.active)
            new.active[i, k] = active
            new.shear[i, k, 0] = sx
            new.shear[i, k, 1] = sy
            new.shear[i, k, 2] = sz


@cuda.jit
def _near_walls_kernel(pos, radius, walls, margin, near_count):
    i = cuda.grid(1)
    if i < pos.shape[0]:
        found = 0
        for w in range(walls.point.shape[0]):
            if _wall_is_near(pos, i, radius, margin, walls, w):
                found += 1
        near_count[i] = found


@cuda.jit
def _carry_walls_kernel(pos, radius, walls, margin, old, new, last_contact_duration):
    i = cuda.grid(1)
    if i < pos.shape[0]:
        before = old.row[i]
        after = new.row[i]
        for w in range(walls.point.shape[0]):
            near, carried, age, sx, sy, sz, closed_age = _carried_wall_pair(
                i, w, pos, radius, walls, margin, before, after, old)
            if after != NO_ROW:
                new.near[after, w] = near
                new.age[after, w] = age
                new.shear[after, w, 0] = sx
                new.shear[after, w, 1] = sy
                new.shear[after, w, 2] = sz
            if not carried and closed_age > 0.0:
                last_contact_duration[i] = closed_age


@cuda.jit
def _marked_rows_kernel(slab_grains, table, counts, marked, flags):
    """flags[a] = 1 where the row of slab_grains[a] holds a marked grain, else 0."""
    a = cuda.grid(1)
    if a < slab_grains.shape[0]:
        flags[a] = 1 if _row_holds_marked(slab_grains[a], table, counts, marked) else 0


@cuda.jit
def _compact_rows_kernel(slab_grains, scanned, out):
    """out[the flagged rows before a] = slab_grains[a], for each flagged a (scanned: the
    flags' inclusive scan)."""
    a = cuda.grid(1)
    if a < slab_grains.shape[0]:
        before = scanned[a - 1] if a > 0 else 0
        if scanned[a] > before:
            out[before] = slab_grains[a]


@cuda.jit
def _slab_starts_kernel(slab_start, scanned, out_start):
    """out_start[s] = the flagged rows before slab s begins."""
    s = cuda.grid(1)
    if s < slab_start.shape[0]:
        a = slab_start[s]
        out_start[s] = scanned[a - 1] if a > 0 else 0


class ListKernels:
    """The contact list's build functions (KERNEL_NAMES), with the CPU backend's parameters,
    over one DeviceMirror (backends/cuda.py)."""

    def __init__(self, mirror: DeviceMirror):
        self.mirror = mirror

    def slab_layout(self, pos, grid, cell_order) -> SlabLayout:
        """dem/contacts.slab_layout on the device: the axis and slab count from the grid (the
        host's), each grain's slab, and the grains in cell order sorted by slab (stable)."""
        counts = [int(grid.shape[a]) - (int(grid.shape[a]) % 2 if grid.box_length[a] > 0 else 0)
                  for a in range(3)]
        axis = int(np.argmax(counts))
        periodic = bool(grid.box_length[axis] > 0.0)
        n_slabs = counts[axis]
        if periodic and n_slabs < MIN_PERIODIC_SLABS:
            n_slabs = 1
        n_slabs = max(n_slabs, 1)
        n = pos.shape[0]
        slab_of = cuda.device_array(n, dtype=np.int32)
        keys = cuda.device_array(n, dtype=np.int64)
        if n:
            self.mirror.run(_slab_kernel, n, (pos, axis, float(grid.origin[axis]),
                                              float(grid.cell_size), int(grid.shape[axis]),
                                              float(grid.box_length[axis]), n_slabs,
                                              cell_order, slab_of, keys))
        by_slab, start = sorted_by_key(keys, n_slabs)
        grains = gathered(self.mirror.device(cell_order), by_slab)
        return SlabLayout(self.mirror.adopt(np.empty(n, dtype=np.int32), slab_of),
                          self.mirror.adopt(np.empty(n, dtype=np.int64), grains),
                          start.copy_to_host(), periodic and n_slabs > 1)

    def keep_half(self, full_table, full_counts, slab_of, n_slabs, wrap, table, counts):
        largest = self.mirror.reduced(
            _half_kernel, full_table.shape[0],
            (full_table, full_counts, slab_of, n_slabs, wrap, table, counts),
            np.zeros(1, dtype=np.int32))
        self.mirror.wrote(table, counts)
        return int(largest[0])

    def partner_ids(self, table, counts, pid, out):
        self.mirror.run(_partner_kernel, table.shape[0], (table, counts, pid, out), (out,))

    def count_near_walls(self, pos, radius, walls, margin, near_count):
        # the walls move on the host (dem/walls.py): their few numbers go down at every call
        self.mirror.run(_near_walls_kernel, pos.shape[0],
                        (pos, radius, self.mirror.fresh(walls), margin, near_count),
                        (near_count,))

    def carry_wall_springs(self, pos, radius, walls, margin, old, new, last_contact_duration):
        self.mirror.run(_carry_walls_kernel, pos.shape[0],
                        (pos, radius, self.mirror.fresh(walls), margin, old, new,
                         last_contact_duration),
                        (new.near, new.age, new.shear, last_contact_duration))

    def transfer_history(self, order, new_pid, old, new):
        self.mirror.run(_carry_kernel, new.table.shape[0], (order, new_pid, old, new),
                        (new.shear, new.active))

    def slab_rows(self, slabs, table, counts, marked) -> SlabRows:
        """dem/contacts.marked_slab_rows on the device: the rows of `slabs` that hold a marked
        grain, in the list's order; the slabs' starts in them come back to the host."""
        n = slabs.grains.shape[0]
        scanned = cuda.device_array(n, dtype=np.int64)
        if n:
            self.mirror.run(_marked_rows_kernel, n,
                            (slabs.grains, table, counts, marked, scanned))
            inclusive_scan(scanned)
        out_start = cuda.device_array(slabs.start.shape[0], dtype=np.int64)
        _slab_starts_kernel[blocks(slabs.start.shape[0]), THREADS_PER_BLOCK](
            cuda.to_device(slabs.start.astype(np.int64)), scanned, out_start)
        start = out_start.copy_to_host().astype(slabs.start.dtype)
        taken = int(start[-1])
        grains = cuda.device_array(taken, dtype=slabs.grains.dtype)
        if taken:
            self.mirror.run(_compact_rows_kernel, n, (slabs.grains, scanned, grains))
        return SlabRows(self.mirror.adopt(np.empty(taken, dtype=slabs.grains.dtype), grains),
                        start)
