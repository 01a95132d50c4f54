"""The sleeping grains' checks on the CUDA backend (`dem.sleeping = "at-rest"`, dem/sleep.py):
one GPU thread per grain, or per row of the contact list, over the CPU loops' grain and pair
bodies (`rest_of_grain`, `count_rest`, `pair_overlap`, `decide_grain`, `freeze_grain`,
`wake_marked_grain`)
and the contact laws' elastic loads.

A check every `dem.sleep_check_every` drifts runs here from start to end: the rest marks, the
contact loads (every row of the list at once; a pair's load is added to both grains with
atomics, so the sums match the CPU's two colours to rounding), and the decisions, whose two
counts are the one thing that comes back. Where a grain fell asleep or woke, AtRest brings the
sleep flags back (`host_values`, n bytes): host code reads them for the motion kinds.
"""
import numpy as np

from ..dem.sleep import (ELASTIC_LOADS, count_rest, decide_grain, freeze_grain, pair_overlap,
                         rest_of_grain, wake_marked_grain)
from .device import DeviceMirror, cuda_module, device_body

cuda = cuda_module()

_rest = device_body(rest_of_grain)
_count_rest = device_body(count_rest)
_overlap = device_body(pair_overlap)
_decide = device_body(decide_grain)
_freeze = device_body(freeze_grain)
_wake_marked = device_body(wake_marked_grain)

#: the sleepers' names of the interface that run kernels (backends/cpu.py documents them)
KERNEL_NAMES = ["mark_resting", "add_contact_loads", "sleep_decide", "freeze_tallies",
                "wake_marked"]


@cuda.jit
def _resting_kernel(grains, sleep, elapsed, sp, check):
    i = cuda.grid(1)
    if i < grains.pos.shape[0]:
        at_rest, counted = _rest(i, grains, sleep.asleep, sleep.external_reference, sp)
        check.resting[i] = at_rest
        check.load[i] = 0.0
        check.busy[i] = 0
        if counted:
            _count_rest(i, at_rest, elapsed, sleep.rest_time, sleep.external_reference,
                        grains.external_force)


def _load_kernel_for(elastic_load):
    """The load kernel for one contact law's elastic load: thread a takes row slabs.grains[a]
    of the half list (dem/sleep.load_pass has the CPU's form)."""
    load_of = device_body(elastic_load)

    @cuda.jit
    def load_kernel(slabs, grains, rows, box, prm, check):
        a = cuda.grid(1) + slabs.start[0]
        if a >= slabs.start[slabs.start.shape[0] - 1]:
            return
        i = slabs.grains[a]
        own = 0.0
        for k in range(rows.counts[i]):
            j = rows.table[i, k]
            overlap, radius_eff = _overlap(i, j, grains.pos, grains.radius, box)
            if overlap <= 0.0:
                continue
            f = load_of(overlap, radius_eff, prm)
            own += f
            cuda.atomic.add(check.load, j, f)
            # several threads may mark one grain busy: they all store the same value
            if not check.resting[j]:
                check.busy[i] = 1
            if not check.resting[i]:
                check.busy[j] = 1
        cuda.atomic.add(check.load, i, own)

    return load_kernel


#: contact law -> its load kernel
LOAD_KERNELS = {law: _load_kernel_for(load) for law, load in ELASTIC_LOADS.items()}


@cuda.jit
def _decide_kernel(grains, tallies, wall_row, walls_move, sleep, check, sp, changes):
    """changes[0] += the grains fallen asleep, changes[1] += those woken."""
    i = cuda.grid(1)
    if i < grains.pos.shape[0]:
        change = _decide(i, grains, tallies, wall_row, walls_move, sleep, check, sp)
        if change > 0:
            cuda.atomic.add(changes, 0, 1)
        elif change < 0:
            cuda.atomic.add(changes, 1, 1)


@cuda.jit
def _freeze_kernel(sleep, tallies, energy):
    i = cuda.grid(1)
    if i < sleep.asleep.shape[0]:
        _freeze(i, sleep, tallies, energy)


@cuda.jit
def _wake_marked_kernel(woken, sleep, count):
    i = cuda.grid(1)
    if i < woken.shape[0] and _wake_marked(i, woken, sleep):
        cuda.atomic.add(count, 0, 1)


class SleepKernels:
    """The sleepers' kernel functions (KERNEL_NAMES), with the CPU backend's parameters, over
    one DeviceMirror (the fluid's, backends/cuda.py)."""

    def __init__(self, mirror: DeviceMirror):
        self.mirror = mirror

    def mark_resting(self, grains, sleep, elapsed, sp, check):
        self.mirror.run(_resting_kernel, grains.pos.shape[0], (grains, sleep, elapsed, sp, check),
                        (sleep.rest_time, sleep.external_reference) + tuple(check))

    def add_contact_loads(self, slabs, grains, rows, box, prm, contact_law, check):
        order = slabs.order()
        visited = int(order.start[-1] - order.start[0])
        if visited > 0:
            self.mirror.run(LOAD_KERNELS[contact_law], visited,
                            (order, grains, rows, box, prm, check), (check.load, check.busy))

    def sleep_decide(self, grains, tallies, wall_row, walls_move, sleep, check, sp):
        changes = self.mirror.reduced(_decide_kernel, grains.pos.shape[0],
                                      (grains, tallies, wall_row, walls_move, sleep, check, sp),
                                      np.zeros(2, dtype=np.int64))
        self.mirror.wrote(grains.vel, grains.omega, *sleep)
        return int(changes[0]), int(changes[1])

    def freeze_tallies(self, sleep, tallies, energy):
        self.mirror.run(_freeze_kernel, sleep.asleep.shape[0], (sleep, tallies, energy),
                        tuple(tallies) + (energy,))

    def wake_marked(self, woken, sleep):
        count = self.mirror.reduced(_wake_marked_kernel, woken.shape[0], (woken, sleep),
                                    np.zeros(1, dtype=np.int64))
        self.mirror.wrote(woken, sleep.asleep, sleep.rest_time)
        return int(count[0])
