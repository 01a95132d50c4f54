"""A set of grains with its contacts, walls and bonds, stepped by velocity Verlet.

One sub-step (`substep`) is: first half-kick and drift -> move walls -> Verlet list if the skin
is used up -> contact, wall and bond forces -> second half-kick. A grains-only case calls run()
from step.py; the coupling will call it for the grain sub-steps of each fluid step.
"""
import time

import numpy as np

from ..backends import cpu as cpu_backend
from ..geometry import Domain
from ..state import FIXED_GRAIN, Grains
from ..timers import PhaseTimers
from .contact import linear_spring_dashpot
from .contacts import ContactList
from .params import BondRows, ContactTallies
from .sleep import NeverSleep
from .substeps import SingleRate
from .wall_contacts import WallContacts
from .walls import PlaneWalls

#: first width of the (half) contact table (it grows when a grain has more partners)
INITIAL_WIDTH = {2: 4, 3: 8}
#: the grains are re-sorted in memory at every this-many-th Verlet-list build (docs/performance.md)
RESORT_EVERY = 16
#: per-grain state saved in checkpoints besides the grains' own arrays
SAVED_PER_GRAIN = ("contact_count", "sliding_count", "wall_shear", "wall_contact_age",
                   "last_contact_duration", "bond_partner",
                   "bond_length", "bond_intact", "bond_shear")
#: saved densely (one spring per grain and wall), held by WallContacts for the grains near a wall
WALL_HISTORY = ("wall_shear", "wall_contact_age")


def check_rows_per_grain(state: dict, count: int) -> None:
    """A grain state (GrainSystem.state_arrays) holds one row per grain in every array: raises
    ValueError naming the first that does not (the builders that subset or join states rely
    on it)."""
    for key, value in state.items():
        if len(value) != count:
            raise ValueError(f"grain state '{key}' holds {len(value)} rows for {count} grains")


class GrainSystem:
    def __init__(self, grains: Grains, params, walls: PlaneWalls, dt: float,
                 skin: float, domain_lo=None, domain_hi=None, periodic=None,
                 contact_law=linear_spring_dashpot, backend=cpu_backend, stepper=None,
                 sleep=None):
        """params: the DEM record (case/records.DemParams). contact_law: one of
        contact.CONTACT_LAWS (`dem.contact`); the loops are compiled
        for it. backend: the module of run.backend that runs the loops (backends/). stepper:
        substeps.SingleRate (default) or substeps.BySize (`dem.substepping`); dt is its step.
        sleep: sleep.NeverSleep (default) or sleep.AtRest (`dem.sleeping`)."""
        self.grains = grains
        self.params = params
        self.contact_law = contact_law
        self.backend = backend
        self.walls = walls
        self.stepper = SingleRate() if stepper is None else stepper
        self.sleep = NeverSleep() if sleep is None else sleep
        self.dt = float(dt)
        self.skin = float(skin)
        self.dim = params.dim
        n = len(grains)
        big = np.full(3, np.inf)
        self.domain_lo = -big if domain_lo is None else np.asarray(domain_lo, float)
        self.domain_hi = big if domain_hi is None else np.asarray(domain_hi, float)
        # a periodic axis spans [domain_lo, domain_hi) exactly; grains wrap around it
        self.periodic = np.zeros(3, dtype=bool) if periodic is None else np.asarray(periodic, bool)
        self.box = np.where(self.periodic, self.domain_hi - self.domain_lo, 0.0)
        self.contacts = ContactList(self.backend, INITIAL_WIDTH[self.dim])
        self.contact_count = np.zeros(n, dtype=np.int32)
        self.sliding_count = np.zeros(n, dtype=np.int32)  # contacts on the Coulomb limit
        self.travel = 0.0  # largest distance a grain may have moved since the coupling's lists
        self.resorts = 0  # grain indices change at each re-sort; the coupling's lists follow
        self.builds_since_sort = 0
        self._identity = np.zeros(0, dtype=np.int64)  # the order of a build without a re-sort
        # marked at every list build
        self.wall_contacts = WallContacts(n, len(walls), self.backend)
        self.last_contact_duration = np.zeros(n)
        self.bond_partner = np.full((n, 0), -1, dtype=np.int64)
        self.bond_length = np.zeros((n, 0))
        self.bond_intact = np.zeros((n, 0), dtype=np.bool_)
        self.bond_shear = np.zeros((n, 0, 3))
        self.broken_tension = np.zeros(n)
        self.bonds_created = 0
        self.time = 0.0
        self.substeps = 0
        self.drift = np.inf
        self.max_speed = 0.0
        self.forces_current = False
        self.index_of_pid = np.zeros(0, dtype=np.int32)  # set by every re-sort
        # sub-step phases: "grain list", "grain contacts", "grain walls", "grain integration"
        self.timers = PhaseTimers()

    # ---- per-grain arrays that travel with the grains when they are re-sorted -------------
    def _per_grain(self):
        return ("contact_count", "sliding_count", "last_contact_duration",
                "bond_partner", "bond_length", "bond_intact", "bond_shear", "broken_tension")

    @property
    def cutoff(self) -> float:
        return 2.0 * float(self.grains.radius.max()) + self.skin

    def rebuild(self, resort: bool = False) -> None:
        """A new Verlet list. The grains are re-sorted in memory by slab and cell at every
        RESORT_EVERY-th build (or when asked); in between, the list is built through the cell
        order without moving them, so that the coupling's lists, which follow the grains'
        indices, stay valid (a re-sort forces the fluid's lists to be rebuilt)."""
        start = time.perf_counter()
        old_partners = self.contacts.partner_pids(self.grains.pid) \
            if len(self.contacts.counts) else None
        self._resort_and_build(old_partners, resort or self.resorts == 0
                               or self.builds_since_sort + 1 >= RESORT_EVERY)
        self.mark_wall_candidates()
        self.timers.add("grain list", time.perf_counter() - start)

    def mark_wall_candidates(self) -> None:
        """The (grain, wall) pairs that may touch before the walls are marked again: those
        within the skin (wall_contacts.py)."""
        g = self.grains
        w = self.walls
        if not self.wall_contacts.fits(len(g), len(w)):
            # grains or walls were replaced
            self.wall_contacts = WallContacts(len(g), len(w), self.backend)
        self.wall_contacts.mark(g.pos, g.radius, w, self.skin, self.last_contact_duration)

    @property
    def wall_shear(self) -> np.ndarray:
        """The wall springs, one per grain and wall (a copy; wall_contacts holds them)."""
        return self.wall_contacts.dense()[0]

    @property
    def wall_contact_age(self) -> np.ndarray:
        return self.wall_contacts.dense()[1]

    def _resort_and_build(self, old_partners, resort: bool = True) -> np.ndarray:
        """Sort the grains (and every per-grain array) by slab and cell when `resort`, rebuild
        the Verlet list and carry the springs over from old_partners (partner ids per old
        row); returns the permutation (the identity when the grains stayed in place)."""
        g = self.grains
        grid, cell_order, cell_start = self.contacts.sort_order(
            g.pos, self.cutoff, self.domain_lo, self.domain_hi, self.periodic, self.dim)
        if resort:
            # slab by slab, by cell within a slab: the order the contact passes visit them. The
            # arrays that loops write are permuted by the backend (a device permutes its own
            # copies), those that host code reads between kernels on the host, which therefore
            # reads the permutation (Grains.HOST_WRITTEN; the sleepers' state: dem/sleep.py)
            take = self.backend.take
            order = self.backend.host_values(self.backend.slab_layout(g.pos, grid,
                                                                      cell_order).grains)
            g.reorder(order, take)
            self.resorts += 1
            self.builds_since_sort = 0
            for name in self._per_grain():
                setattr(self, name, take(getattr(self, name), order))
            self.wall_contacts.reorder(order, take)
            self.stepper.reorder(order, take)
            self.sleep.reorder(order, take)
            new_index = np.empty_like(order)
            new_index[order] = np.arange(len(g), dtype=np.int64)
            cell_order = take(new_index, cell_order)
            if self.resorts == 1:
                self.backend.to_host()  # the set-up's first build: host code reads the grains
        else:
            self.builds_since_sort += 1
            # one identity kept between builds, so that a device keeps its copy of it
            if len(self._identity) != len(g):
                self._identity = np.arange(len(g), dtype=np.int64)
            order = self._identity
        self.contacts.build(g.pos, g.pid, grid, cell_start, self.cutoff, order, old_partners,
                            cell_order)
        self.stepper.after_build(self)
        self.sleep.after_build(self)
        self.drift = 0.0
        # bonds name partners by id; ids only move here, so the lookup is built here, not per step
        self.index_of_pid = np.full(int(g.pid.max()) + 1 if len(g) else 0, -1, dtype=np.int32)
        self.index_of_pid[g.pid] = np.arange(len(g))
        return order

    # ---- bonds --------------------------------------------------------------------------
    def create_bonds(self, tolerance: float) -> int:
        """Bond every pair whose gap is below `tolerance` (a length) now; returns the count."""
        if self.drift == np.inf:
            self.rebuild()
        self.backend.to_host()  # the list is read below, where a device built it
        g = self.grains
        n = len(g)
        rows = [[] for _ in range(n)]
        for i in range(n):
            for k in range(self.contacts.counts[i]):  # the half list: each pair once
                j = self.contacts.table[i, k]
                dist = float(np.linalg.norm(g.pos[i] - g.pos[j]))
                if dist - g.radius[i] - g.radius[j] < tolerance:
                    rows[i].append((int(g.pid[j]), dist))
                    rows[j].append((int(g.pid[i]), dist))
        width = max((len(r) for r in rows), default=0)
        self.bond_partner = np.full((n, width), -1, dtype=np.int64)
        self.bond_length = np.zeros((n, width))
        self.bond_intact = np.zeros((n, width), dtype=np.bool_)
        self.bond_shear = np.zeros((n, width, 3))
        for i, row in enumerate(rows):
            for b, (partner, dist) in enumerate(row):
                self.bond_partner[i, b] = partner
                self.bond_length[i, b] = dist
                self.bond_intact[i, b] = True
        self.bonds_created = int(sum(len(r) for r in rows) // 2)
        self.forces_current = False
        return self.bonds_created

    @property
    def intact_bonds(self) -> int:
        return int(self.bond_intact.sum() // 2)

    @property
    def broken_bonds(self) -> int:
        return self.bonds_created - self.intact_bonds

    # ---- forces and the sub-step --------------------------------------------------------
    def bundle(self):
        """The grains' bundle for the DEM loops: the sleepers (sleep.py) are fixed in it."""
        return self.sleep.bundle(self)

    def domain(self) -> Domain:
        """The domain's bounds, periodic axes and dimension as one record."""
        return Domain(self.domain_lo, self.domain_hi, self.periodic, self.dim)

    def tallies(self) -> ContactTallies:
        """The per-grain contact and sliding counts as one bundle for the loops."""
        return ContactTallies(self.contact_count, self.sliding_count)

    @property
    def contact_slabs(self):
        """The rows of the list that a contact pass visits: all, or those with an awake grain."""
        return self.sleep.contact_slabs(self)

    def compute_forces(self) -> None:
        """The forces at the current state, as the stepper splits them (substeps.py)."""
        self.stepper.compute_forces(self)
        self.forces_current = True

    def add_contact_forces(self, arrays, tallies, dt, selection, slabs) -> None:
        """Adds to the bundle `arrays` the grain-grain contacts of `selection` in the rows of
        `slabs`, the bonds, and the wall contacts of the grains of `selection`, each spring
        advanced by dt."""
        g = self.grains
        prm = self.params
        backend = self.backend
        start = time.perf_counter()
        backend.add_grain_contacts(arrays, slabs, self.contacts.rows(), self.box, dt, prm,
                                   self.contact_law, tallies, selection)
        if self.bond_partner.shape[1]:
            backend.bond_forces(arrays, BondRows(self.bond_partner, self.bond_length,
                                                 self.bond_intact, self.bond_shear),
                                self.index_of_pid, self.box, dt, prm, self.broken_tension)
        contacts_done = time.perf_counter()
        self.timers.add("grain contacts", contacts_done - start)
        w = self.walls
        if len(w):
            if not self.wall_contacts.fits(len(g), len(w)):  # changed since the marking
                self.mark_wall_candidates()
            backend.wall_contact_forces(arrays, w.arrays(), self.wall_contacts.rows(),
                                        self.last_contact_duration, dt, prm, self.contact_law,
                                        tallies, selection)
            self.timers.add("grain walls", time.perf_counter() - contacts_done)

    def set_external_force(self, force) -> None:
        """New external (fluid) forces. Forces of the current state keep their contacts: the old
        external force in them is swapped for the new one rather than recomputed (that would
        advance the tangential springs twice)."""
        if self.forces_current:
            self.stepper.swap_external(self, force)
        self.backend.set_rows(self.grains.external_force, force)

    def prepare(self) -> None:
        """Forces at the current state (needed before the first half-kick)."""
        if self.drift == np.inf:
            self.rebuild()
        self.walls.move(self.time)
        self.compute_forces()

    def drift_step(self, arrays, kick: float, dt: float) -> None:
        """Kick by `kick` with the forces of the bundle `arrays` and drift by dt; then the
        Verlet list, the walls and their marking as the grains' travel requires."""
        start = time.perf_counter()
        self.max_speed = self.backend.grain_first_half(arrays, kick, dt, self.params,
                                                       self.domain_lo, self.box)
        self.timers.add("grain integration", time.perf_counter() - start)
        self.time += dt
        self.substeps += 1
        self.drift += dt * self.max_speed
        self.travel += dt * self.max_speed
        self.wall_contacts.grain_travel += dt * self.max_speed
        if 2.0 * self.drift >= self.skin:
            self.rebuild()
        self.walls.move(self.time)
        if self.wall_contacts.stale(self.walls, self.skin):  # a moving wall closes in
            self.mark_wall_candidates()
        self.sleep.after_drift(self, dt)

    def kick(self, arrays, dt: float) -> None:
        """A kick by dt/2 with the forces of the bundle `arrays`."""
        start = time.perf_counter()
        self.backend.grain_second_half(arrays, dt, self.params)
        self.timers.add("grain integration", time.perf_counter() - start)

    def run(self, substeps: int) -> None:
        """`substeps` steps of dt, by the stepper (substeps.py); velocities are whole-step
        again when run() returns."""
        idled = False
        while substeps > 0 and self.motionless():
            # nothing can move: a sub-step only advances the clock, up to the next sleep check
            # (the water may wake a sleeping bed there)
            piece = self.sleep.idle_steps(substeps)
            self.time += piece * self.dt
            self.substeps += piece
            self.walls.move(self.time)
            self.sleep.idle(self, piece, piece * self.dt)
            substeps -= piece
            idled = True
        if substeps > 0:
            if idled or not self.forces_current or self.drift == np.inf:
                self.prepare()  # every grain was at rest: no spring moves in the recomputation
            self.stepper.advance(self, substeps)
        self.sleep.freeze(self)

    def substep(self) -> None:
        self.run(1)

    def motionless(self) -> bool:
        """Every grain fixed or asleep, and at rest (a held bed, as in the packed-bed and
        seepage checks; a bed asleep): no force can move any of them, so a sub-step changes
        nothing but the time."""
        g = self.grains
        # where the state is: a device's velocities are newer than the host's
        return not self.sleep.awake_free(self).any() and self.backend.first_moving(
            g.vel, g.omega) < 0

    # ---- diagnostics --------------------------------------------------------------------
    def free(self) -> np.ndarray:
        return self.grains.kind != FIXED_GRAIN

    def energies(self) -> dict:
        g = self.grains
        free = self.free()
        m = g.mass[free]
        v2 = np.einsum("ij,ij->i", g.vel[free], g.vel[free])
        w2 = np.einsum("ij,ij->i", g.omega[free], g.omega[free])
        gravity = np.array([self.params.gx, self.params.gy, self.params.gz])
        return {"grain_kinetic_energy": 0.5 * float(np.sum(m * v2)),
                "grain_rotational_energy": 0.5 * float(np.sum(g.inertia[free] * w2)),
                "grain_potential_energy": -float(np.sum(m * (g.pos[free] @ gravity))),
                "grain_elastic_energy": float(g.elastic_energy[free].sum())}

    def total_energy(self) -> float:
        return sum(self.energies().values())

    def speeds(self) -> np.ndarray:
        v = self.grains.vel[self.free()]
        return np.sqrt(np.einsum("ij,ij->i", v, v))

    def state_arrays(self) -> dict:
        g = self.grains
        out = dict(g.persistent_arrays(), force=g.force, torque=g.torque,
                   elastic_energy=g.elastic_energy, external_force=g.external_force)
        out.update({f"contact_{k}": v for k, v in self.contacts.arrays(g.pid).items()})
        out["wall_shear"], out["wall_contact_age"] = self.wall_contacts.dense()
        for name in SAVED_PER_GRAIN:
            if name not in WALL_HISTORY:
                out[name] = getattr(self, name)
        out.update(self.stepper.saved_arrays())
        out.update(self.sleep.saved_arrays())
        return out

    def restore(self, arrays: dict, scalars: dict) -> None:
        """Continue from state_arrays(): grains, springs (by partner id) and bonds."""
        self.grains = Grains.from_persistent(arrays)
        for name in SAVED_PER_GRAIN:
            if name not in WALL_HISTORY:
                setattr(self, name, np.ascontiguousarray(arrays[name]))
        n = len(self.grains)
        self.wall_contacts = WallContacts(n, len(self.walls), self.backend)
        self.wall_contacts.set_dense(arrays["wall_shear"], arrays["wall_contact_age"])
        self.broken_tension = np.zeros(n)
        self.bonds_created = int(scalars.get("bonds_created", 0))
        self.time = float(scalars.get("grain_time", 0.0))
        self.substeps = int(scalars.get("grain_substeps", 0))
        self.contacts = ContactList(self.backend, INITIAL_WIDTH[self.dim])
        self.contacts.counts = np.ascontiguousarray(arrays["contact_counts"])
        self.contacts.shear = np.ascontiguousarray(arrays["contact_shear"])
        self.contacts.active = np.ascontiguousarray(arrays["contact_active"])
        order = self._resort_and_build(np.ascontiguousarray(arrays["contact_partner_pid"]))
        self.backend.to_host()  # the restore below is NumPy's, on the host's arrays
        # the saved forces belong to the saved state: recomputing them would advance the springs
        for name in ("force", "torque", "elastic_energy", "external_force"):
            setattr(self.grains, name, np.ascontiguousarray(arrays[name])[order])
        self.walls.move(self.time)
        self.mark_wall_candidates()
        self.forces_current = self.stepper.restore(self, arrays, order)
        self.sleep.restore(arrays, scalars, order)
        self.sleep.after_build(self)

    def scalars(self) -> dict:
        return {"bonds_created": self.bonds_created, "grain_time": self.time,
                "grain_substeps": self.substeps, **self.sleep.scalars()}
