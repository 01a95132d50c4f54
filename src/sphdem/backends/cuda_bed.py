"""The paper model's bed boundary on the CUDA backend (coupling/bed.py): one GPU thread per
grain, column, fluid particle or lattice node, over the CPU loops' bodies (`grain_column_top`,
`held_top`, `fluid_node`, `bed_node_kept`, `bed_node_position`, and the bed rules' grain
bodies), and the particles' rebuild (`flag_values`, `stack_rows`, `full`) in device
memory.

A rebuild of the bed (coupling/coupler.regenerate_bed, at every fluid list rebuild) runs here
from start to end: the grains' column tops by atomic max, the hold on descent, the water's
cells, the nodes kept (compacted by cuda_sort's scan), their positions, and the particles'
arrays without the old bed and with the new one. Two numbers come back: the highest top
(for the levels to visit) and the count of the nodes kept.
"""
import math

import numpy as np

from ..coupling.bed import (OFF_GRID, bed_node_kept, bed_node_position, fluid_node,
                            grain_column_top, held_top)
from ..coupling.drivers import grain_slow_at
from .cuda_sort import launch, set_values_kernel
from .device import DeviceMirror, cuda_module, device_body

cuda = cuda_module()

_column_top = device_body(grain_column_top)
_held_top = device_body(held_top)
_fluid_node = device_body(fluid_node)
_node_kept = device_body(bed_node_kept)
_node_position = device_body(bed_node_position)
_slow = device_body(grain_slow_at)

#: the bed's names of the interface that run kernels (backends/cpu.py documents them)
KERNEL_NAMES = ["slow_grains", "column_tops", "hold_columns", "highest_top", "mark_fluid_cells",
                "bed_node_flags", "bed_nodes", "flag_values", "stack_rows", "full"]


@cuda.jit
def _slow_kernel(kind, contact_count, vel, rest_speed, out):
    k = cuda.grid(1)
    if k < kind.shape[0]:
        out[k] = _slow(k, kind, contact_count, vel, rest_speed)


@cuda.jit
def _column_tops_kernel(pos, radius, in_bed, x_range, surface, tops):
    """tops (all -inf on entry) = each column's highest grain top, by atomic max."""
    k = cuda.grid(1)
    if k < pos.shape[0]:
        c, top = _column_top(k, pos, radius, in_bed, x_range, surface)
        if c != OFF_GRID:
            ny = tops.shape[1]
            cuda.atomic.max(tops, (c // ny, c % ny), top)


@cuda.jit
def _hold_kernel(resting_tops, seen_tops, lower_since, time, hold_time):
    c = cuda.grid(1)
    ny = resting_tops.shape[1]
    if c < resting_tops.shape[0] * ny:
        ix, iy = c // ny, c % ny
        top, since = _held_top(resting_tops[ix, iy], seen_tops[ix, iy], lower_since[ix, iy],
                               time, hold_time)
        seen_tops[ix, iy] = top
        lower_since[ix, iy] = since


@cuda.jit
def _highest_kernel(tops, highest):
    c = cuda.grid(1)
    ny = tops.shape[1]
    if c < tops.shape[0] * ny:
        cuda.atomic.max(highest, 0, tops[c // ny, c % ny])


@cuda.jit
def _fluid_cells_kernel(pos, kind, surface, layout, occupied):
    i = cuda.grid(1)
    if i < pos.shape[0]:
        node = _fluid_node(i, pos, kind, surface, layout)
        if node != OFF_GRID:
            occupied[node] = 1


@cuda.jit
def _node_flags_kernel(surface, layout, occupied, kept):
    node = cuda.grid(1)
    if node < kept.shape[0]:
        kept[node] = _node_kept(node, surface, layout, occupied)


@cuda.jit
def _nodes_kernel(nodes, surface, layout, pid_start, pos, pid):
    r = cuda.grid(1)
    if r < nodes.shape[0]:
        x, y, z = _node_position(nodes[r], surface, layout)
        pos[r, 0] = x
        pos[r, 1] = y
        pos[r, 2] = z
        pid[r] = pid_start + r


@cuda.jit
def _flag_values_kernel(values, which, equal, flags):
    i = cuda.grid(1)
    if i < values.shape[0]:
        flags[i] = (values[i] == which) == equal


@cuda.jit
def _stack_kernel(first, second, out):
    """out's rows: first's, then second's (all three (rows, width))."""
    r = cuda.grid(1)
    if r < out.shape[0]:
        n_first = first.shape[0]
        for c in range(out.shape[1]):
            out[r, c] = first[r, c] if r < n_first else second[r - n_first, c]


def _rows(array):
    """A device array seen as (rows, width): width 1 for a 1D one."""
    return array.reshape(array.shape[0], int(np.prod(array.shape[1:])))


class BedKernels:
    """The bed's names of the interface on the device copies of `mirror` (DeviceMirror)."""

    def __init__(self, mirror: DeviceMirror):
        self.mirror = mirror

    def slow_grains(self, kind, contact_count, vel, rest_speed, out):
        self.mirror.run(_slow_kernel, kind.shape[0], (kind, contact_count, vel, rest_speed, out),
                        (out,))

    def column_tops(self, pos, radius, in_bed, x_range, surface, tops):
        """bed.column_tops; `tops` (surface.tops) is set to -inf first, as the CPU loop does."""
        flat = self.mirror.device(tops).reshape(tops.size)
        if tops.size:
            launch(set_values_kernel, tops.size, flat, -math.inf)
        self.mirror.run(_column_tops_kernel, pos.shape[0],
                        (pos, radius, in_bed, x_range, surface, tops), (tops,))

    def hold_columns(self, resting_tops, seen_tops, lower_since, time, hold_time):
        self.mirror.run(_hold_kernel, resting_tops.shape[0] * resting_tops.shape[1],
                        (resting_tops, seen_tops, lower_since, time, hold_time),
                        (seen_tops, lower_since))

    def highest_top(self, tops) -> float:
        """bed.highest_top: the one number that comes back."""
        return float(self.mirror.reduced(_highest_kernel, tops.shape[0] * tops.shape[1],
                                         (tops,), np.full(1, -math.inf))[0])

    def mark_fluid_cells(self, pos, kind, surface, layout, occupied):
        self.mirror.run(_fluid_cells_kernel, pos.shape[0], (pos, kind, surface, layout, occupied),
                        (occupied,))

    def bed_node_flags(self, surface, layout, occupied, kept):
        self.mirror.run(_node_flags_kernel, kept.shape[0], (surface, layout, occupied, kept),
                        (kept,))

    def bed_nodes(self, nodes, surface, layout, pid_start, pos, pid):
        self.mirror.run(_nodes_kernel, nodes.shape[0],
                        (nodes, surface, layout, pid_start, pos, pid), (pos, pid))

    def flag_values(self, values, which, equal, flags):
        self.mirror.run(_flag_values_kernel, values.shape[0], (values, which, equal, flags),
                        (flags,))

    def stack_rows(self, first, second):
        """state.stack_rows on the device: a new host array whose device copy holds first's
        rows, then second's."""
        a, b = self.mirror.device(first), self.mirror.device(second)
        out = cuda.device_array((a.shape[0] + b.shape[0],) + a.shape[1:], dtype=a.dtype)
        if out.size:
            launch(_stack_kernel, out.shape[0], _rows(a), _rows(b), _rows(out))
        return self.mirror.adopt(np.empty(out.shape, dtype=first.dtype), out)

    def full(self, shape, value, dtype):
        """state.full in device memory: a new host array whose device copy holds `value`
        everywhere (to_host() fills the host's)."""
        shape = (shape,) if np.isscalar(shape) else tuple(shape)
        size = int(np.prod(shape))
        flat = cuda.device_array(size, dtype=dtype)
        if size:
            launch(set_values_kernel, size, flat, value)
        return self.mirror.adopt(np.empty(shape, dtype=dtype), flat.reshape(*shape))
