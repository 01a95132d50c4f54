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


@njit(cache=True, parallel=True)
def mark_resting(grains, sleep, elapsed, sp, resting):
    """resting[i]: grain i at rest now (a sleeper is): slow, its net force within
    wake_force_change x m g of balance, its fluid force steady. The rest time of the awake free
    grains grows by `elapsed`, or restarts (with the fluid force's reference) when they are not
    at rest. grains: state.GrainArrays (the grains' own motion kinds); sleep: SleepArrays."""
    vel, omega, radius, mass, kind = (grains.vel, grains.omega, grains.radius, grains.mass,
                                      grains.kind)
    force, external_force = grains.force, grains.external_force
    asleep, rest_time, external_reference = (sleep.asleep, sleep.rest_time,
                                             sleep.external_reference)
    for i in prange(vel.shape[0]):
        if asleep[i]:
            resting[i] = 1
            continue
        still = contact_speed(i, vel, omega, radius) < sp.sleep_speed
        if kind[i] == FIXED_GRAIN:
            resting[i] = 1 if still else 0
            continue
        floor = sp.wake_force_change * mass[i] * sp.weight_per_mass
        balanced = np.sqrt(force[i, 0] ** 2 + force[i, 1] ** 2 + force[i, 2] ** 2) <= floor
        steady = force_change(i, external_force, external_reference) <= floor
        if still and balanced and steady:
            resting[i] = 1
            rest_time[i] += elapsed
        else:
            resting[i] = 0
            rest_time[i] = 0.0
            for a in range(3):
                external_reference[i, a] = external_force[i, a]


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
                dx, dy, dz = pair_separation(i, j, pos, box)
                reach = radius[i] + radius[j]
                dist = np.sqrt(dx * dx + dy * dy + dz * dz)
                if dist >= reach:
                    continue
                f = elastic_load(reach - dist, radius[i] * radius[j] / reach, prm)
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


def add_contact_loads(slabs, grains, rows, box, prm, contact_law, check):
    """check.load and check.busy (CheckArrays) from the touching pairs of the list's `slabs`
    (a SlabLayout) by the load pass of `contact_law`, colour 0 then colour 1."""
    in_two_colours(LOAD_PASSES[contact_law], slabs, grains, rows, box, prm, check)


@njit(cache=True)
def decide(grains, tallies, near_moving_wall, sleep, check, sp):
    """Each grain's sleep or wake by the tests of the module docstring; returns (fallen asleep,
    woken). grains: state.GrainArrays (own motion kinds); tallies: params.ContactTallies;
    sleep: SleepArrays; check: CheckArrays."""
    vel, omega, mass, kind = grains.vel, grains.omega, grains.mass, grains.kind
    external_force, energy = grains.external_force, grains.elastic_energy
    contacts, sliding = tallies.contacts, tallies.sliding
    asleep, rest_time, load_reference, external_reference = (
        sleep.asleep, sleep.rest_time, sleep.load_reference, sleep.external_reference)
    frozen_contacts, frozen_sliding, frozen_energy = (
        sleep.frozen_contacts, sleep.frozen_sliding, sleep.frozen_energy)
    load, busy = check.load, check.busy
    slept = 0
    woke = 0
    for i in range(vel.shape[0]):
        if kind[i] == FIXED_GRAIN:
            continue
        floor = mass[i] * sp.weight_per_mass
        if asleep[i]:
            loaded = abs(load[i] - load_reference[i]) > sp.wake_force_change * max(
                load_reference[i], floor)
            flowed = force_change(i, external_force, external_reference) > (
                sp.wake_force_change * floor)
            if loaded or flowed or near_moving_wall[i]:
                asleep[i] = 0
                rest_time[i] = 0.0
                woke += 1
        elif rest_time[i] >= sp.sleep_time and not busy[i] and not near_moving_wall[i]:
            asleep[i] = 1
            slept += 1
            load_reference[i] = load[i]
            frozen_contacts[i] = contacts[i]
            frozen_sliding[i] = sliding[i]
            frozen_energy[i] = energy[i]
            for a in range(3):
                vel[i, a] = 0.0
                omega[i, a] = 0.0
                external_reference[i, a] = external_force[i, a]
    return slept, woke


@njit(cache=True, parallel=True)
def freeze_tallies(sleep, tallies, energy):
    """The sleepers' contact and sliding counts (tallies: params.ContactTallies) and elastic
    energy, as when they fell asleep (sleep: SleepArrays)."""
    asleep, frozen_contacts, frozen_sliding, frozen_energy = (
        sleep.asleep, sleep.frozen_contacts, sleep.frozen_sliding, sleep.frozen_energy)
    contacts, sliding = tallies.contacts, tallies.sliding
    for i in prange(asleep.shape[0]):
        if asleep[i]:
            contacts[i] = frozen_contacts[i]
            sliding[i] = frozen_sliding[i]
            energy[i] = frozen_energy[i]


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

    def reorder(self, order) -> None:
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
            if system.backend.wake_by_neighbours(slabs.grains, rows, g.arrays(), self.asleep,
                                                 self.params.wake_speed, self.woken):
                system.backend.to_host()  # the marks, where a device wrote them
                hit = self.woken != 0
                self.woken[:] = 0
                self.wakes += int(hit.sum())
                self.asleep[hit] = 0
                self.rest_time[hit] = 0.0
                self._update(system)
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
        check = CheckArrays(np.zeros(n, dtype=np.uint8), np.zeros(n), np.zeros(n, dtype=np.uint8))
        backend = system.backend
        backend.mark_resting(grains, sleep, elapsed, sp, check.resting)
        backend.add_contact_loads(system.contacts.slabs, grains, system.contacts.rows(),
                                  system.box, system.params, system.contact_law, check)
        self.since_check = 0
        self.elapsed = 0.0
        slept, woke = backend.sleep_decide(grains, system.tallies(),
                                           self._near_moving_wall(system), sleep, check, sp)
        self.sleeps += slept
        self.wakes += woke
        if slept or woke:
            self._update(system)

    @staticmethod
    def _near_moving_wall(system) -> np.ndarray:
        """The grains within the skin of a wall, when a wall moves (the gate)."""
        if not system.walls.motions:
            return np.zeros(len(system.grains), dtype=np.bool_)
        return system.wall_contacts.row >= 0

    # ---- lists, checkpoints -------------------------------------------------------------------
    def after_build(self, system) -> None:
        self._update(system)

    def reorder(self, order) -> None:
        if len(self.asleep) != len(order):
            return  # a restore replaces the state next
        for name in SLEEP_FIELDS:
            setattr(self, name, np.ascontiguousarray(getattr(self, name)[order]))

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
