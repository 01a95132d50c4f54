"""The CUDA backend's cell sort, re-sort and row picks: the points sorted by cell, every array
of a record permuted, and the rows of a list picked and compacted, on the device
(backends/cuda.py), so that a rebuild copies back only a few counts.

The sort is the CPU's counting sort (neighbors.counting_sort) done in parallel: the bounding
box by atomic min and max (its 6 numbers come to the host, where neighbors.grid_from_bounds
makes the CPU's grid from them), each point's cell (neighbors.cell_id) and the cells' counts by
atomic adds, their prefix sum (a scan in shared memory, block by block, then over the blocks'
totals), and each point put in its cell's next free slot by an atomic add. The atomics fill a
cell in no fixed order, so each cell's points are then put in ascending index, which is the
order the CPU's serial pass leaves: `order` and `cell_start` equal the CPU's exactly. The
same scan gives each nonzero entry of a flag array its place (nonzero_rows, np.flatnonzero's
order).
"""
import math
from dataclasses import fields

import numpy as np

from ..neighbors import cell_id, grid_from_bounds
from ..neighbors import cell_sort as host_cell_sort
from .device import THREADS_PER_BLOCK, blocks, cuda_module, device_body

cuda = cuda_module()

_cell_id = device_body(cell_id)


@cuda.jit
def _point_bounds_kernel(pos, bounds):
    """bounds[0:3] = -min, bounds[3:6] = max of every point's coordinates (atomic max)."""
    i = cuda.grid(1)
    if i < pos.shape[0]:
        for d in range(3):
            cuda.atomic.max(bounds, d, -pos[i, d])
            cuda.atomic.max(bounds, 3 + d, pos[i, d])


@cuda.jit
def set_values_kernel(values, value):
    """values[i] = value for every i of a 1D array (a count's zeros, a list's -1, a new
    array's constant: backends/cuda_bed.full)."""
    i = cuda.grid(1)
    if i < values.shape[0]:
        values[i] = value


@cuda.jit
def _cell_ids_kernel(pos, origin, cell_size, shape, box_length, ids):
    """ids[i] = point i's cell (neighbors.cell_ids)."""
    i = cuda.grid(1)
    if i < pos.shape[0]:
        ids[i] = _cell_id(pos, i, origin, cell_size, shape, box_length)


@cuda.jit
def _scan_block_kernel(values, block_totals):
    """Each block's THREADS_PER_BLOCK values replaced by their inclusive prefix sum
    (Hillis-Steele in shared memory); the block's total into block_totals."""
    shared = cuda.shared.array(THREADS_PER_BLOCK, dtype=np.int64)
    t = cuda.threadIdx.x
    i = cuda.grid(1)
    shared[t] = values[i] if i < values.shape[0] else 0
    cuda.syncthreads()
    step = 1
    while step < THREADS_PER_BLOCK:
        below = shared[t - step] if t >= step else 0
        cuda.syncthreads()
        shared[t] += below
        cuda.syncthreads()
        step *= 2
    if i < values.shape[0]:
        values[i] = shared[t]
    if t == THREADS_PER_BLOCK - 1:
        block_totals[cuda.blockIdx.x] = shared[t]


@cuda.jit
def _add_block_offsets_kernel(values, scanned_totals):
    """Each value after the first block gets the sum of the blocks before its own."""
    i = cuda.grid(1)
    b = cuda.blockIdx.x
    if i < values.shape[0] and b > 0:
        values[i] += scanned_totals[b - 1]


@cuda.jit
def _place_kernel(ids, next_free, order):
    """Point i into the next free slot of its cell (slots taken in no fixed order)."""
    i = cuda.grid(1)
    if i < ids.shape[0]:
        slot = cuda.atomic.add(next_free, ids[i], 1)
        order[slot] = i


@cuda.jit
def _order_cells_kernel(cell_start, order):
    """Each cell's points in ascending index (insertion sort: a cell holds a few tens)."""
    c = cuda.grid(1)
    if c < cell_start.shape[0] - 1:
        first, end = cell_start[c], cell_start[c + 1]
        for s in range(first + 1, end):
            key = order[s]
            t = s - 1
            while t >= first and order[t] > key:
                order[t + 1] = order[t]
                t -= 1
            order[t + 1] = key


@cuda.jit
def _take_rows_kernel(source, index, target):
    """target[r] = source[index[r]], row by row (both arrays seen as 2D)."""
    r = cuda.grid(1)
    if r < target.shape[0]:
        row = index[r]
        for k in range(target.shape[1]):
            target[r, k] = source[row, k]


@cuda.jit
def _flag_kernel(values, flags):
    """flags[i] = 1 where values[i] is nonzero, else 0."""
    i = cuda.grid(1)
    if i < values.shape[0]:
        flags[i] = 1 if values[i] != 0 else 0


@cuda.jit
def _compact_kernel(values, scanned, out):
    """out[the count of nonzero entries before i] = i, for each nonzero entry i (the scan of
    the flags gives each its place: ascending order, as np.flatnonzero)."""
    i = cuda.grid(1)
    if i < values.shape[0] and values[i] != 0:
        out[scanned[i] - 1] = i


@cuda.jit
def _number_kernel(index, out):
    r = cuda.grid(1)
    if r < index.shape[0]:
        out[index[r]] = r


@cuda.jit
def _mark_kernel(index, flags):
    r = cuda.grid(1)
    if r < index.shape[0]:
        flags[index[r]] = True


def inclusive_scan(values) -> None:
    """values (a device array of int64) replaced by its inclusive prefix sum."""
    n_blocks = blocks(values.shape[0])
    totals = cuda.device_array(n_blocks, dtype=np.int64)
    _scan_block_kernel[n_blocks, THREADS_PER_BLOCK](values, totals)
    if n_blocks > 1:
        inclusive_scan(totals)
        _add_block_offsets_kernel[n_blocks, THREADS_PER_BLOCK](values, totals)


@cuda.jit
def _key_count_kernel(keys, counts):
    i = cuda.grid(1)
    if i < keys.shape[0]:
        cuda.atomic.add(counts, keys[i] + 1, 1)


def sorted_by_key(keys, n_keys):
    """neighbors.counting_sort on the device: (order, start) for `keys` (on the device) in
    0 .. n_keys - 1: the indices sorted by key, ascending within a key (stable), and each key's
    start in order (n_keys + 1 values)."""
    start = cuda.device_array(n_keys + 1, dtype=np.int64)
    launch(set_values_kernel, n_keys + 1, start, 0)
    order = cuda.device_array(keys.shape[0], dtype=np.int64)
    if keys.shape[0] == 0:
        return order, start
    launch(_key_count_kernel, keys.shape[0], keys, start)
    inclusive_scan(start)
    next_free = cuda.device_array(n_keys, dtype=np.int64)
    next_free.copy_to_device(start[:n_keys])
    launch(_place_kernel, keys.shape[0], keys, next_free, order)
    launch(_order_cells_kernel, n_keys, start, order)
    return order, start


def gathered(source, index):
    """A new device array holding the rows `index` of `source` (both on the device)."""
    rows = index.shape[0]
    target = cuda.device_array((rows,) + source.shape[1:], dtype=source.dtype)
    width = int(np.prod(source.shape[1:]))  # 1 for a 1D array
    if rows and width:
        launch(_take_rows_kernel, rows, source.reshape(source.shape[0], width), index,
                target.reshape(rows, width))
    return target


def launch(kernel, n, *args):
    """kernel over n items, one thread each, on device arrays."""
    kernel[blocks(n), THREADS_PER_BLOCK](*args)


def point_bounds(device_pos):
    """(lowest, highest) coordinate along each axis of n >= 1 points on the device, on the
    host (the one copy back: six numbers)."""
    bounds = cuda.to_device(np.full(6, -math.inf))
    launch(_point_bounds_kernel, device_pos.shape[0], device_pos, bounds)
    bounds = bounds.copy_to_host()
    return -bounds[:3], bounds[3:]


class SortKernels:
    """cell_sort and take_rows on the device copies of `mirror` (device.DeviceMirror)."""

    def __init__(self, mirror):
        self.mirror = mirror

    def cell_sort(self, pos, cell_size, domain_lo, domain_hi, periodic, dim):
        """neighbors.cell_sort on the device: (grid, order, cell_start), with order and
        cell_start new host arrays whose values are on the device (the mirror's newer copies;
        to_host() fills them). The grid is the CPU's, from the device's bounding box."""
        n = pos.shape[0]
        if n == 0:
            return host_cell_sort(pos, cell_size, domain_lo, domain_hi, periodic, dim)
        device_pos = self.mirror.device(pos)
        lo, hi = point_bounds(device_pos)
        grid = grid_from_bounds(lo, hi, cell_size, domain_lo, domain_hi, periodic, dim)
        ids = cuda.device_array(n, dtype=np.int64)
        launch(_cell_ids_kernel, n, device_pos, cuda.to_device(grid.origin), grid.cell_size,
                cuda.to_device(grid.shape), cuda.to_device(grid.box_length), ids)
        order, cell_start = sorted_by_key(ids, grid.count)
        return (grid, self.mirror.adopt(np.empty(n, dtype=np.int64), order),
                self.mirror.adopt(np.empty(grid.count + 1, dtype=np.int64), cell_start))

    def take_rows(self, record, index) -> None:
        """state.take_rows on the device: every array of the dataclass `record` replaced by a
        new host array whose rows `index` of the old one are its device copy."""
        for f in fields(record):
            value = getattr(record, f.name)
            if isinstance(value, np.ndarray):
                setattr(record, f.name, self.take(value, index))

    def take(self, array, index):
        """state.take on the device: a new host array whose device copy holds array's rows
        `index`."""
        target = gathered(self.mirror.device(array), self.mirror.device(index))
        return self.mirror.adopt(np.empty(target.shape, dtype=array.dtype), target)

    def nonzero_rows(self, flags):
        """state.nonzero_rows on the device: the flags' scan gives each nonzero entry its
        place; the count (the scan's last value) is the one number that comes back."""
        n = flags.shape[0]
        if n == 0:
            return np.zeros(0, dtype=np.int64)
        values = self.mirror.device(flags)
        scanned = cuda.device_array(n, dtype=np.int64)
        launch(_flag_kernel, n, values, scanned)
        inclusive_scan(scanned)
        count = int(scanned[n - 1:].copy_to_host()[0])
        out = cuda.device_array(count, dtype=np.int64)
        if count:
            launch(_compact_kernel, n, values, scanned, out)
        return self.mirror.adopt(np.empty(count, dtype=np.int64), out)

    def mark_rows(self, flags, index) -> None:
        """state.mark_rows on the device copy of flags."""
        if index.shape[0]:
            self.mirror.run(_mark_kernel, index.shape[0], (index, flags), written=(flags,))


    def number_rows(self, out, index) -> None:
        """state.number_rows on the device copy of out."""
        self.mirror.run(set_values_kernel, out.shape[0], (out, -1), written=(out,))  # no row
        if index.shape[0]:
            self.mirror.run(_number_kernel, index.shape[0], (index, out), written=(out,))


#: the interface names these kernels implement (backends/cpu.py documents them)
KERNEL_NAMES = ["cell_sort", "take_rows", "take", "nonzero_rows", "mark_rows", "number_rows"]
