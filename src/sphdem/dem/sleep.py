"""Sleeping grains (`dem.sleeping`): a grain at rest among grains at rest is not integrated.

The paper holds the grains beyond 2h below the bed surface as a fixed boundary. sphdem reads that
as rigid-body engines do (islands put to sleep):

- "never": every free grain is integrated at every step;
- "at-rest": every `dem.sleep_check_every` sub-steps, a free grain falls asleep when it has been
  at rest for `dem.sleep_time` (|v| + R|omega| below `dem.sleep_speed`; its net force in
  balance, |F| <= `dem.wake_force_change` x m g, so that a grain at rest that is about to fall,
  as a column at its release, is not at rest; its fluid force steady, within the same bound of
  its value when the rest began), and every grain touching it is at rest too (or asleep, or a
  resting fixed grain).

A sleeping grain is a fixed sphere for the loops (its motion kind is FIXED_GRAIN): it is not
integrated, its velocity and spin are zero, a contact of two sleeping grains is not evaluated
(its spring and force stay as they were: neither grain moves), and a contact with an awake grain
acts on the awake grain only, with the sleeper's mass infinite in m*. Its contact count, sliding
count and elastic energy stay as they were when it fell asleep (the gauges and the coupler's
mobilisation rule read them). It wakes
- at once (every sub-step, `wake_by_neighbours`) when a listed partner moves faster than
  `dem.wake_speed`;
- at the next check when the elastic normal load of its contacts, sum_j F_el(delta_ij), differs
  from its value when it fell asleep by more than wake_force_change x max(that value, m g), or its
  fluid force by more than wake_force_change x m g (the water reaches it), or a moving wall is
  within the skin.
Sleeping and waking are counted (`sleeps`, `wakes`), and the sleeping count is a gauge of
series.csv (`sleeping_grains`).
"""
import math
from collections import namedtuple

import numpy as np
from numba import njit, prange

from ..state import FIXED_GRAIN
from .contact import hertz_mindlin, linear_spring_dashpot
from .contacts import in_two_colours
from .drivers import pair_separation
from .hertz import hertz_normal_force
from .laws import spring_dashpot_force

#: the thresholds of "at-rest", passed to the loops by value
SleepParams = namedtuple("SleepParams", [
    "sleep_speed",  # m/s: |v| and R|omega| of a grain at rest
    "wake_speed",  # m/s: a partner faster than this wakes a sleeper
    "sleep_time",  # s at rest before sleeping
    "wake_force_change",  # a fraction of the reference load (or of m g)
    "weight_per_mass",  # |g| [m/s^2]: the floor of the load and fluid-force tests is m |g|
])
#: per-grain state of "at-rest" that travels with the grains (re-sorted, saved in checkpoints),
#: as one bundle for the loops: the sleep flag, the time at rest, the contact load and the fluid
#: force when the rest began, and the tallies and elastic energy frozen at sleep
SleepArrays = namedtuple("SleepArrays", [
    "asleep", "rest_time", "load_reference", "external_reference",
    "frozen_contacts", "frozen_sliding", "frozen_energy"])
SLEEP_FIELDS = SleepArrays._fields
#: what a check gathers before it decides: who is at rest now, the elastic normal load of each
#: grain's contacts, and whether a touching partner is not at rest
CheckArrays = namedtuple("CheckArrays", ["resting", "load", "busy"])


@njit(cache=True, inline="always")
def linear_elastic_load(overlap, radius_eff, prm):
    """The elastic normal force of the linear spring: Eq. 22 (laws.spring_dashpot_force) without
    its dashpot, K^n delta."""
    return spring_dashpot_force(prm.normal_stiffness, 0.0, overlap, 0.0)


@njit(cache=True, inline="always")
def hertz_elastic_load(overlap, radius_eff, prm):
    """The elastic normal force of Hertz: (4/3) E* sqrt(R*) delta^(3/2) (hertz.py)."""
    return hertz_normal_force(prm.contact_modulus, radius_eff, overlap)


@njit(cache=True, inline="always")
def contact_speed(i, vel, omega, radius):
    """The fastest a point of grain i moves: |v| + R |omega|."""
    v = math.sqrt(vel[i, 0] ** 2 + vel[i, 1] ** 2 + vel[i, 2] ** 2)  # math: a device law too
    w = math.sqrt(omega[i, 0] ** 2 + omega[i, 1] ** 2 + omega[i, 2] ** 2)
    return v + radius[i] * w


@njit(cache=True, inline="always")
def force_change(i, force, reference):
    return math.sqrt((force[i, 0] - reference[i, 0]) ** 2 + (force[i, 1] - reference[i, 1]) ** 2
                     + (force[i, 2] - reference[i, 2]) ** 2)


@njit(cache=True, inline="always")
def woken_by_pair(i, j, grains, asleep, wake_speed):
    """The sleeper of the listed pair (i, j) that its awake partner wakes, moving faster than
    wake_speed; -1 where none (both awake, both asleep, or the partner slow)."""
    if asleep[i] == asleep[j]:
        return -1
    mover, sleeper = (j, i) if asleep[i] else (i, j)
    if contact_speed(mover, grains.vel, grains.omega, grains.radius) > wake_speed:
        return sleeper
    return -1


@njit(cache=True, parallel=True)
def wake_by_neighbours(slab_grains, rows, grains, asleep, wake_speed, woken):
    """woken[s] = 1 for every sleeper s with a listed partner that is awake and moves faster than
    wake_speed, over the rows `slab_grains` (the rows that hold an awake grain) of the contact
    list `rows` (ContactRows). Returns whether any woke (several rows may mark one sleeper: the
    same value)."""
    table, counts = rows.table, rows.counts
    any_woken = 0
    for a in prange(slab_grains.shape[0]):
        i = slab_grains[a]
        for k in range(counts[i]):
            sleeper = woken_by_pair(i, table[i, k], grains, asleep, wake_speed)
            if sleeper >= 0:
                woken[sleeper] = 1
                any_woken += 1
    return any_woken > 0


@njit(cache=True, inline="always")
def rest_of_grain(i, grains, asleep, external_reference, sp):
    """(1 when grain i is at rest now, else 0; whether its rest time counts): a sleeper is at
    rest; a fixed grain is when slow; an awake free grain when slow, its net force within
    wake_force_change x m g of balance and its fluid force steady, and its rest time counts.
    Reads only (a loop over prange loses writes made through a bundle's fields, so the loops
    store): the grain body of mark_resting."""
    if asleep[i]:
        return 1, False
    still = contact_speed(i, grains.vel, grains.omega, grains.radius) < sp.sleep_speed
    if grains.kind[i] == FIXED_GRAIN:
        return (1 if still else 0), False
    force = grains.force
    floor = sp.wake_force_change * grains.mass[i] * sp.weight_per_mass
    balanced = math.sqrt(force[i, 0] ** 2 + force[i, 1] ** 2 + force[i, 2] ** 2) <= floor
    steady = force_change(i, grains.external_force, external_reference) <= floor
    return (1 if still and balanced and steady else 0), True


@njit(cache=True, inline="always")
def count_rest(i, resting, elapsed, rest_time, external_reference, external_force):
    """Grain i's rest time grows by `elapsed` while it rests, or restarts, with the reference of
    its fluid force, when it does not."""
    if resting:
        rest_time[i] += elapsed
        return
    rest_time[i] = 0.0
    for a in range(3):
        external_reference[i, a] = external_force[i, a]


@njit(cache=True, parallel=True)
def mark_resting(grains, sleep, elapsed, sp, check):
    """The start of a check: check.resting (CheckArrays) by rest_of_grain for every grain, the
    rest times by count_rest, and check.load and check.busy zeroed for the load pass.
    grains: state.GrainArrays (the grains' own motion kinds); sleep: SleepArrays."""
    asleep, rest_time, external_reference = (sleep.asleep, sleep.rest_time,
                                             sleep.external_reference)
    external_force = grains.external_force
    resting, load, busy = check.resting, check.load, check.busy
    for i in prange(grains.vel.shape[0]):
        at_rest, counted = rest_of_grain(i, grains, asleep, external_reference, sp)
        resting[i] = at_rest
        load[i] = 0.0
        busy[i] = 0
        if counted:
            count_rest(i, at_rest, elapsed, rest_time, external_reference, external_force)


@njit(cache=True, inline="always")
def pair_overlap(i, j, pos, radius, box):
    """(overlap, R* = R_i R_j / (R_i + R_j)) of grains i and j; the overlap is <= 0 where they
    do not touch. The pair body of the load pass."""
    dx, dy, dz = pair_separation(i, j, pos, box)
    reach = radius[i] + radius[j]
    return reach - math.sqrt(dx * dx + dy * dy + dz * dz), radius[i] * radius[j] / reach


@njit(inline="always")
def load_pass(colour, slabs, grains, rows, box, prm, elastic_load, check):
    """check.load[i] += the elastic normal force of each touching pair, both grains;
    check.busy[i] = 1 when a touching partner is not at rest (check: CheckArrays; rows:
    ContactRows; slabs: params.SlabOrder). Slabs of one colour (drivers.grain_contact_pass
    says why that is race-free)."""
    pos, radius = grains.pos, grains.radius
    table, counts = rows.table, rows.counts
    resting, load, busy = check.resting, check.load, check.busy
    slab_grains, slab_start = slabs.grains, slabs.start
    n_slabs = slab_start.shape[0] - 1
    for q in prange((n_slabs - colour + 1) // 2):
        slab = colour + 2 * q
        for a in range(slab_start[slab], slab_start[slab + 1]):
            i = slab_grains[a]
            for k in range(counts[i]):
                j = table[i, k]
                overlap, radius_eff = pair_overlap(i, j, pos, radius, box)
                if overlap <= 0.0:
                    continue
                f = elastic_load(overlap, radius_eff, prm)
                load[i] += f
                load[j] += f
                if not resting[j]:
                    busy[i] = 1
                if not resting[i]:
                    busy[j] = 1


@njit(cache=True, parallel=True)
def linear_load_pass(colour, slabs, grains, rows, box, prm, check):
    """load_pass for the linear spring-dashpot."""
    load_pass(colour, slabs, grains, rows, box, prm, linear_elastic_load, check)


@njit(cache=True, parallel=True)
def hertz_load_pass(colour, slabs, grains, rows, box, prm, check):
    """load_pass for Hertz-Mindlin."""
    load_pass(colour, slabs, grains, rows, box, prm, hertz_elastic_load, check)


#: contact law -> its load pass (compiled with the law inlined, as drivers.GRAIN_PASSES)
LOAD_PASSES = {linear_spring_dashpot: linear_load_pass, hertz_mindlin: hertz_load_pass}
#: contact law -> its elastic normal load (a device's load kernels take it from here)
ELASTIC_LOADS = {linear_spring_dashpot: linear_elastic_load, hertz_mindlin: hertz_elastic_load}


def add_contact_loads(slabs, grains, rows, box, prm, contact_law, check):
    """check.load and check.busy (CheckArrays) from the touching pairs of the list's `slabs`
    (a SlabLayout) by the load pass of `contact_law`, colour 0 then colour 1."""
    in_two_colours(LOAD_PASSES[contact_law], slabs, grains, rows, box, prm, check)


@njit(cache=True, inline="always")
def decide_grain(i, grains, tallies, wall_row, walls_move, sleep, check, sp):
    """Grain i's sleep or wake by the tests of the module docstring: returns 1 when it falls
    asleep, -1 when it wakes, 0 otherwise (the grain body of decide). A moving wall is near
    where walls_move and the grain has a wall row (wall_row[i] >= 0)."""
    if grains.kind[i] == FIXED_GRAIN:
        return 0
    external_force = grains.external_force
    near_moving_wall = walls_move and wall_row[i] >= 0
    floor = grains.mass[i] * sp.weight_per_mass
    if sleep.asleep[i]:
        reference = sleep.load_reference[i]
        loaded = abs(check.load[i] - reference) > sp.wake_force_change * max(reference, floor)
        flowed = force_change(i, external_force, sleep.external_reference) > (
            sp.wake_force_change * floor)
        if loaded or flowed or near_moving_wall:
            sleep.asleep[i] = 0
            sleep.rest_time[i] = 0.0
            return -1
        return 0
    if sleep.rest_time[i] < sp.sleep_time or check.busy[i] or near_moving_wall:
        return 0
    sleep.asleep[i] = 1
    sleep.load_reference[i] = check.load[i]
    sleep.frozen_contacts[i] = tallies.contacts[i]
    sleep.frozen_sliding[i] = tallies.sliding[i]
    sleep.frozen_energy[i] = grains.elastic_energy[i]
    for a in range(3):
        grains.vel[i, a] = 0.0
        grains.omega[i, a] = 0.0
        sleep.external_reference[i, a] = external_force[i, a]
    return 1


@njit(cache=True)
def decide(grains, tallies, wall_row, walls_move, sleep, check, sp):
    """decide_grain for every grain; returns (fallen asleep, woken). grains: state.GrainArrays
    (own motion kinds); tallies: params.ContactTallies; wall_row: the grains' wall rows
    (wall_contacts.WallRows.row); sleep: SleepArrays; check: CheckArrays. A serial loop: its
    body writes through the bundles' fields, which a prange loop would lose."""
    slept = 0
    woke = 0
    for i in range(grains.vel.shape[0]):
        change = decide_grain(i, grains, tallies, wall_row, walls_move, sleep, check, sp)
        slept += 1 if change > 0 else 0
        woke += 1 if change < 0 else 0
    return slept, woke


@njit(cache=True, inline="always")
def freeze_grain(i, sleep, tallies, energy):
    """A sleeper's contact and sliding counts and elastic energy as when it fell asleep (the
    grain body of freeze_tallies)."""
    if sleep.asleep[i]:
        tallies.contacts[i] = sleep.frozen_contacts[i]
        tallies.sliding[i] = sleep.frozen_sliding[i]
        energy[i] = sleep.frozen_energy[i]


@njit(cache=True)
def freeze_tallies(sleep, tallies, energy):
    """freeze_grain for every grain (tallies: params.ContactTallies; sleep: SleepArrays; a
    serial loop, as decide's, once at a run's end)."""
    for i in range(sleep.asleep.shape[0]):
        freeze_grain(i, sleep, tallies, energy)


@njit(cache=True, inline="always")
def wake_marked_grain(i, woken, sleep):
    """Grain i wakes where wake_by_neighbours marked it, and its mark is cleared: returns 1
    then, else 0 (the grain body of wake_marked)."""
    if woken[i] == 0:
        return 0
    woken[i] = 0
    sleep.asleep[i] = 0
    sleep.rest_time[i] = 0.0
    return 1


@njit(cache=True)
def wake_marked(woken, sleep):
    """wake_marked_grain for every grain; returns how many woke (a serial loop, as decide's)."""
    count = 0
    for i in range(woken.shape[0]):
        count += wake_marked_grain(i, woken, sleep)
    return count


class NeverSleep:
    """dem.sleeping = "never": every free grain is integrated."""

    sleeping = 0
    sleeps = 0
    wakes = 0

    def bundle(self, system):
        return system.grains.arrays()

    def contact_slabs(self, system):
        return system.contacts.slabs

    def awake_free(self, system):
        return system.free()

    def after_drift(self, system, dt: float) -> None:
        pass

    def idle_steps(self, substeps: int) -> int:
        return substeps

    def idle(self, system, substeps: int, elapsed: float) -> None:
        pass

    def after_build(self, system) -> None:
        pass

    def reorder(self, order, take) -> None:
        pass

    def freeze(self, system) -> None:
        pass

    def saved_arrays(self) -> dict:
        return {}

    def scalars(self) -> dict:
        return {}

    def restore(self, arrays, scalars, order) -> None:
        pass


class AtRest:
    """dem.sleeping = "at-rest" (module docstring)."""

    def __init__(self, params: SleepParams, check_every: int):
        """The loops are the grain system's backend's, the elastic load its contact law's."""
        self.params = params
        self.check_every = int(check_every)
        self.since_check = 0  # drifts since the last check
        self.elapsed = 0.0  # time since the last check
        self.sleeps = 0
        self.wakes = 0
        self.rows = None  # SlabRows of the awake grains
        self.motion_kind = np.zeros(0, dtype=np.int8)
        self.woken = np.zeros(0, dtype=np.uint8)  # wake_by_neighbours' marks, kept zeroed
        self.check_arrays = None  # CheckArrays, made by the backend (in a device's memory)
        self._fit(0)

    def _fit(self, n: int) -> None:
        self.asleep = np.zeros(n, dtype=np.uint8)
        self.rest_time = np.zeros(n)
        self.load_reference = np.zeros(n)
        self.external_reference = np.zeros((n, 3))
        self.frozen_contacts = np.zeros(n, dtype=np.int32)
        self.frozen_sliding = np.zeros(n, dtype=np.int32)
        self.frozen_energy = np.zeros(n)

    @property
    def sleeping(self) -> int:
        return int(self.asleep.sum())

    def arrays(self) -> SleepArrays:
        """The per-grain state as one bundle for the loops (taken anew after a re-sort)."""
        return SleepArrays(*(getattr(self, name) for name in SLEEP_FIELDS))

    # ---- what the loops see -------------------------------------------------------------------
    def _update(self, system) -> None:
        """The motion kinds and the awake rows after the sleepers changed."""
        g = system.grains
        if len(self.asleep) != len(g):
            self._fit(len(g))
        self.motion_kind = np.where(self.asleep != 0, FIXED_GRAIN, g.kind).astype(g.kind.dtype)
        if system.contacts.slabs is not None and len(system.contacts.counts) == len(g):
            rows = system.contacts.rows()
            self.rows = system.backend.slab_rows(system.contacts.slabs, rows.table, rows.counts,
                                                 (self.asleep == 0).view(np.uint8))

    def bundle(self, system):
        """The grains' bundle with the sleepers fixed."""
        if len(self.motion_kind) != len(system.grains):
            self._update(system)
        return system.grains.arrays()._replace(kind=self.motion_kind)

    def contact_slabs(self, system):
        if self.rows is None:
            self._update(system)
        return self.rows if self.rows is not None else system.contacts.slabs

    def awake_free(self, system):
        if len(self.asleep) != len(system.grains):
            self._update(system)  # before the first list build
        return system.free() & (self.asleep == 0)

    # ---- the tests ----------------------------------------------------------------------------
    def after_drift(self, system, dt: float) -> None:
        """After each drift (sub-step, or fine step of a step by size class): a sleeper wakes at
        once when an awake partner moves fast; every check_every drifts, the check."""
        self.elapsed += dt
        self.since_check += 1
        if self.asleep.any():
            rows = system.contacts.rows()
            g = system.grains
            if len(self.woken) != len(g):
                self.woken = np.zeros(len(g), dtype=np.uint8)
            slabs = self.contact_slabs(system)
            backend = system.backend
            if backend.wake_by_neighbours(slabs.grains, rows, g.arrays(), self.asleep,
                                          self.params.wake_speed, self.woken):
                self.wakes += int(backend.wake_marked(self.woken, self.arrays()))
                self._sleepers_changed(system)
        if self.since_check >= self.check_every:
            self.check(system, self.elapsed)

    def idle_steps(self, substeps: int) -> int:
        """Sub-steps to the next check (of `substeps`)."""
        return max(1, min(substeps, self.check_every - self.since_check))

    def idle(self, system, substeps: int, elapsed: float) -> None:
        """No grain moved for `substeps` sub-steps (all asleep or fixed): counted as drifts; the
        check when it is due, for the water's force."""
        self.since_check += substeps
        self.elapsed += elapsed
        if self.since_check >= self.check_every:
            self.check(system, self.elapsed)

    def check(self, system, elapsed: float) -> None:
        """The rest times, the loads, and who sleeps or wakes (module docstring)."""
        g = system.grains
        n = len(g)
        if len(self.asleep) != n:
            self._fit(n)
        if system.contacts.slabs is None or len(system.contacts.counts) != n:
            return  # no list yet
        sp = self.params
        grains, sleep = g.arrays(), self.arrays()
        backend = system.backend
        if self.check_arrays is None or len(self.check_arrays.load) != n:
            self.check_arrays = CheckArrays(backend.empty((n,), np.uint8),
                                            backend.empty((n,), np.float64),
                                            backend.empty((n,), np.uint8))
        check = self.check_arrays
        backend.mark_resting(grains, sleep, elapsed, sp, check)
        backend.add_contact_loads(system.contacts.slabs, grains, system.contacts.rows(),
                                  system.box, system.params, system.contact_law, check)
        self.since_check = 0
        self.elapsed = 0.0
        # a grain near a moving wall (the gate) stays awake: its wall row, when walls move
        slept, woke = backend.sleep_decide(grains, system.tallies(), system.wall_contacts.row,
                                           bool(system.walls.motions), sleep, check, sp)
        self.sleeps += int(slept)
        self.wakes += int(woke)
        if slept or woke:
            self._sleepers_changed(system)

    def _sleepers_changed(self, system) -> None:
        """After a wake or a check that changed who sleeps: the sleep flags back on the host
        (a device's loops wrote them; host code reads them), then the motion kinds and rows."""
        system.backend.host_values(self.asleep)
        self._update(system)

    # ---- lists, checkpoints -------------------------------------------------------------------
    def after_build(self, system) -> None:
        self._update(system)

    def reorder(self, order, take) -> None:
        """The sleepers' state in the grains' new order: the flags on the host (host code reads
        them, and they are kept equal to a device's copy), the rest by the backend's `take`
        (a device's loops write them)."""
        if len(self.asleep) != len(order):
            return  # a restore replaces the state next
        self.asleep = np.ascontiguousarray(self.asleep[order])
        for name in SLEEP_FIELDS[1:]:
            setattr(self, name, take(getattr(self, name), order))

    def freeze(self, system) -> None:
        """The sleepers' tallies and energy as when they fell asleep (after a run)."""
        if self.asleep.any():
            system.backend.freeze_tallies(self.arrays(), system.tallies(),
                                          system.grains.elastic_energy)

    def saved_arrays(self) -> dict:
        return {f"sleep_{name}": getattr(self, name) for name in SLEEP_FIELDS}

    def scalars(self) -> dict:
        return {"sleep_since_check": self.since_check, "sleep_elapsed": self.elapsed,
                "sleeps": self.sleeps, "wakes": self.wakes}

    def restore(self, arrays, scalars, order) -> None:
        """The state from a checkpoint (one written without sleeping leaves every grain awake)."""
        self._fit(len(order))
        if "sleep_asleep" in arrays:
            for name in SLEEP_FIELDS:
                setattr(self, name, np.ascontiguousarray(arrays[f"sleep_{name}"])[order])
        self.since_check = int(scalars.get("sleep_since_check", 0))
        self.elapsed = float(scalars.get("sleep_elapsed", 0.0))
        self.sleeps = int(scalars.get("sleeps", 0))
        self.wakes = int(scalars.get("wakes", 0))
