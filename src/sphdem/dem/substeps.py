"""How the grains are stepped (`dem.substepping`): one step for every grain, or a step per size
class.

"single": velocity Verlet with one step for all grains, dt_factor x Eq. 35 of the lightest
grain (system.py).

"by-size": the grains finer than `dem.fine_diameter` (default grains.smallest_diameter: the
inflow's fine sand among the bed's) are the fine class; the others the coarse class. The
step dt is dt_factor x Eq. 35 of the lightest coarse grain, and the forces are split by the
class of the contact (reversible multiple time stepping, r-RESPA: Tuckerman, Berne & Martyna
1992, J. Chem. Phys. 97, 1990):

    slow force  F_s: body forces (gravity, the fluid's force), contacts of two coarse grains,
                     the coarse grains' wall contacts
    fast force  F_f: every contact with a fine grain (its reduced mass is at most the fine
                     grain's, so it needs the fine step), the fine grains' wall contacts

    v += (dt/2) F_s/m
    n times:  v += (dt/2n) F_f/m,  x += (dt/n) v,  F_f(x),  v += (dt/2n) F_f/m
    F_s(x),   v += (dt/2) F_s/m

with n = ceil(dt / dt_fine), dt_fine = dt_factor x Eq. 35 of the lightest fine grain. With one
class it is the single step exactly (the same arithmetic). Every grain drifts at the fine step;
the coarse contacts, most of the work, are evaluated once per dt.
"""
from dataclasses import dataclass

import numpy as np

from .drivers import EVERY_PAIR
from .params import COARSE, FINE, ContactTallies, ForceSums, PairSelection


class SingleRate:
    """Every grain at one step (system.py's velocity Verlet)."""

    inner_steps = 1

    def compute_forces(self, system) -> None:
        arrays = system.bundle()
        tallies = system.tallies()
        system.backend.grain_body_forces(arrays, system.params, tallies)
        system.add_contact_forces(arrays, tallies, system.dt, EVERY_PAIR, system.contact_slabs)

    def advance(self, system, substeps: int) -> None:
        """`substeps` velocity-Verlet steps. Between two steps the closing half-kick of one and
        the opening half-kick of the next are one kick by dt (the same arithmetic, one pass
        over the grains less); velocities are whole-step again on return."""
        dt = system.dt
        for k in range(substeps):
            system.drift_step(system.bundle(), dt if k > 0 else 0.5 * dt, dt)
            system.compute_forces()
        system.kick(system.bundle(), dt)

    def swap_external(self, system, new_external) -> None:
        system.backend.shift_external_force(system.grains.force, system.grains.external_force,
                                            new_external)

    def after_build(self, system) -> None:
        pass

    def reorder(self, order, take) -> None:
        pass

    def saved_arrays(self) -> dict:
        return {}

    def restore(self, system, arrays, order) -> bool:
        return True


#: the per-grain arrays of a ForcePart (re-sorted with the grains, saved in checkpoints)
PART_FIELDS = ("force", "torque", "energy", "contacts", "sliding")


@dataclass
class ForcePart:
    """The slow or the fast part of the grains' forces, with its own energy and tallies."""
    force: np.ndarray
    torque: np.ndarray
    energy: np.ndarray
    contacts: np.ndarray
    sliding: np.ndarray

    @classmethod
    def zeros(cls, n: int) -> "ForcePart":
        return cls(np.zeros((n, 3)), np.zeros((n, 3)), np.zeros(n), np.zeros(n, np.int32),
                   np.zeros(n, np.int32))

    def bundle(self, arrays):
        """The grains' bundle with this part's force, torque and energy in place of theirs."""
        return arrays._replace(force=self.force, torque=self.torque, elastic_energy=self.energy)

    def tallies(self) -> ContactTallies:
        return ContactTallies(self.contacts, self.sliding)

    def sums(self) -> ForceSums:
        return ForceSums(self.force, self.torque, self.energy, self.contacts, self.sliding)


class BySize:
    """A step per size class (module docstring): the grains with radius below `fine_radius` take
    `inner_steps` fine steps per step of the system."""

    def __init__(self, fine_radius: float, inner_steps: int):
        if inner_steps < 2:
            raise ValueError(f"a step by size class needs at least 2 fine steps per step (got "
                             f"{inner_steps}): use the single step")
        self.fine_radius = float(fine_radius)
        self.inner_steps = int(inner_steps)
        self.step_class = np.zeros(0, dtype=np.int8)
        self.slow = ForcePart.zeros(0)
        self.fast = ForcePart.zeros(0)
        self.fine_slabs = None

    # ---- classes and lists ------------------------------------------------------------------
    def _fit(self, n: int) -> None:
        if len(self.slow.force) != n:
            self.slow = ForcePart.zeros(n)
            self.fast = ForcePart.zeros(n)

    def after_build(self, system) -> None:
        """The classes from the radii, and the rows of the fast pass, at every list build."""
        g = system.grains
        if system.bond_partner.shape[1]:
            raise ValueError("dem.substepping = 'by-size' does not step bonds: use "
                             "dem.substepping = 'single' with bonds.enabled")
        self._fit(len(g))
        self.step_class = np.where(g.radius < self.fine_radius, FINE, COARSE).astype(np.int8)
        rows = system.contacts.rows()
        self.fine_slabs = system.backend.slab_rows(system.contacts.slabs, rows.table,
                                                   rows.counts,
                                                   (self.step_class == FINE).view(np.uint8))

    def reorder(self, order, take) -> None:
        """The parts' per-grain sums follow the grains (take: the backend's)."""
        for part in (self.slow, self.fast):
            if len(part.force) != len(order):
                continue  # a restore replaces the parts next
            for name in PART_FIELDS:
                setattr(part, name, take(getattr(part, name), order))

    # ---- forces -----------------------------------------------------------------------------
    def slow_forces(self, system) -> None:
        arrays = self.slow.bundle(system.bundle())
        tallies = self.slow.tallies()
        system.backend.grain_body_forces(arrays, system.params, tallies)
        system.add_contact_forces(arrays, tallies, system.dt,
                                  PairSelection(self.step_class, COARSE), system.contact_slabs)

    def fast_forces(self, system) -> None:
        arrays = self.fast.bundle(system.bundle())
        tallies = self.fast.tallies()
        system.backend.grain_clear_forces(arrays, tallies)
        system.add_contact_forces(arrays, tallies, system.dt / self.inner_steps,
                                  PairSelection(self.step_class, FINE), self.fine_slabs)

    def combine(self, system) -> None:
        """The grains' force, torque, energy and tallies: the sum of the parts (what the
        coupling, the gauges and the output read)."""
        g = system.grains
        system.backend.add_force_parts(self.slow.sums(), self.fast.sums(), ForceSums(
            g.force, g.torque, g.elastic_energy, system.contact_count, system.sliding_count))

    def compute_forces(self, system) -> None:
        self.slow_forces(system)
        self.fast_forces(system)
        self.combine(system)

    def swap_external(self, system, new_external) -> None:
        for force in (self.slow.force, system.grains.force):
            system.backend.shift_external_force(force, system.grains.external_force,
                                                new_external)

    # ---- the step ---------------------------------------------------------------------------
    def advance(self, system, substeps: int) -> None:
        """`substeps` steps of the system, each of inner_steps fine steps (module docstring);
        the slow kicks that meet between two steps are one; velocities are whole-step on
        return."""
        n = self.inner_steps
        dt = system.dt
        fine_dt = dt / n
        system.kick(self.slow.bundle(system.bundle()), dt)
        for k in range(substeps):
            for s in range(n):
                system.drift_step(self.fast.bundle(system.bundle()),
                                  fine_dt if s > 0 else 0.5 * fine_dt, fine_dt)
                self.fast_forces(system)
            system.kick(self.fast.bundle(system.bundle()), fine_dt)
            self.slow_forces(system)
            system.kick(self.slow.bundle(system.bundle()),
                        2.0 * dt if k < substeps - 1 else dt)
        self.combine(system)

    # ---- checkpoints ------------------------------------------------------------------------
    def saved_arrays(self) -> dict:
        out = {}
        for label, part in (("slow", self.slow), ("fast", self.fast)):
            for name in PART_FIELDS:
                out[f"{label}_{name}"] = getattr(part, name)
        return out

    def restore(self, system, arrays, order) -> bool:
        """The parts from a checkpoint (False when it holds none: it was written by the single
        step, and the forces must be recomputed)."""
        if "slow_force" not in arrays:
            return False
        self._fit(len(order))
        for label, part in (("slow", self.slow), ("fast", self.fast)):
            for name in PART_FIELDS:
                setattr(part, name, np.ascontiguousarray(arrays[f"{label}_{name}"])[order])
        return True
