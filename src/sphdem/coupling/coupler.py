"""The coupling of one simulation: its pair lists, its per-grain fields and forces, and what it
hands to each side. step.py calls it; the laws are in laws.py, the loops in drivers.py."""
import math

import numba
import numpy as np

from ..backends import loops_for
from ..neighbors import NeighborTable, Pairs
from ..sph.kernels import SUPPORT
from ..state import BED_WALL, FLUID, FREE_GRAIN
from .bed import NO_SURFACE, BedLattice, SurfaceHold, bed_particle_nodes, bed_surface
from .laws import MOBILISED_MOVING, MOBILISED_SLIDING, fluid_side_volume
from .params import GrainFluidFields, GrainFluidForces


MOBILISATION_RULES = {"sliding": MOBILISED_SLIDING, "moving": MOBILISED_MOVING}
#: the fields from the fluid, held for the grains of Coupling.active only
ACTIVE_FIELDS = GrainFluidFields._fields


class Coupling:
    """Fields at the grains, fluid forces on them, the reaction on the fluid and alpha_s: the
    paper's model (coupling.model = "paper"), in which the water does not see the grains'
    volume and the resting bed is a boundary (docs/paper_model.md 4). averaged.py holds the
    locally averaged model, built on this one."""

    def __init__(self, sim, section, bed_lattice: BedLattice | None, params):
        """params: the coupling's record (case/records.coupling_record)."""
        self.sim = sim
        self.dim = sim.dim
        self.section = section
        grains = sim.grains.grains
        self.slab = section.slab(sim.case.grains.diameter)
        self.fluid_side_scale = params.fluid_side_scale
        self.bed_lattice = bed_lattice if section.bed_boundary else None
        self.surface = None  # of the resting grains, set with the bed boundary particles
        self.hold = None
        if self.bed_lattice is not None:
            self.bed_columns = self.bed_lattice.columns(sim.domain_lo, sim.domain_hi)
            if section.bed_hold_time > 0:
                self.hold = SurfaceHold(section.bed_hold_time, self.bed_columns)
        self.bed_pid_start = None  # the first bed particle's pid, after every other one's
        self.cutoff = sim.cutoff  # the fluid list's reach: 2h (1 + skin)
        # the coupling's loops: the backend's, or its host view where it runs this phase on the
        # host (backends.loops_for). Each entry point below brings the state to the host first
        # (a no-op on the CPU): the host view's loops do so too, but the NumPy code between
        # them reads and writes the arrays itself
        self.backend = loops_for(sim.backend, "coupling")
        self.table = NeighborTable(capacity=32, fill=self.backend.fill_neighbor_table)
        self.grain_step = sim.grains.dt  # the grain step of Eq. 35 with its safety factor
        self.substeps = 1
        self.d50 = sim.case.grains.diameter
        self.porosity_due = True  # the grain sums of the porosity need taking
        self.travel_at_porosity = 0.0
        self.porosity_updates = 0
        self.near_fluid = np.zeros(len(grains), dtype=bool)
        self.active = np.zeros(0, dtype=np.int64)
        # padded so that two threads never share a cache line
        self.fit_scratch = np.zeros((numba.config.NUMBA_NUM_THREADS, 16, 4))
        self.drag_relaxation = math.inf
        self.params = params
        self.built_at_resort = -1
        self.fluid_laplacian = np.zeros((len(sim.particles), 3))
        # the grain volume (all, mobilised) within each fluid particle's support, for alpha_s
        self.volume_near = (np.zeros(0), np.zeros(0))
        self._allocate(len(grains), 0)

    def _allocate(self, n, n_active):
        """Zeros: the forces, the porosity and the exposed and mobilised marks per grain; the
        fields from the fluid per grain of `active` (ACTIVE_FIELDS: row m is grain active[m],
        per_grain() spreads them out). Each update overwrites them in place (no array is
        replaced between rebuilds, so a device backend keeps its copies)."""
        self.exposed = np.zeros(n, dtype=bool)
        self.mobilised = np.zeros(n, dtype=bool)
        self.returns = np.zeros(n, dtype=bool)  # returns_to_fluid's marks
        self.force = np.zeros((n, 3))
        self.buoyancy = np.zeros((n, 3))  # its buoyancy part (Eq. 33), for the diagnostics
        self.porosity = np.ones(n)
        self.slip = np.zeros(n)
        self.grain_sum = np.zeros(n)
        self.fluid_sum = np.zeros(n_active)
        self.u_bar = np.zeros((n_active, 3))
        self.rho_bar = np.zeros(n_active)
        self.mu_bar = np.zeros(n_active)
        self.grad_p = np.zeros((n_active, 3))
        self.laplacian_u = np.zeros((n_active, 3))
        self.pressure_acc = np.zeros((n_active, 3))
        self.fluid_neighbours = np.zeros(n_active, dtype=np.int32)
        self.eps_bar = np.ones(n_active)  # the water's eps at the grain (averaged model)
        self.pair_weight = np.zeros((n_active, self.table.capacity))

    def fields(self) -> GrainFluidFields:
        """The fields from the fluid as one bundle (ACTIVE_FIELDS, in order)."""
        return GrainFluidFields(*(getattr(self, name) for name in ACTIVE_FIELDS))

    def forces(self) -> GrainFluidForces:
        return GrainFluidForces(self.porosity, self.slip, self.buoyancy, self.force)

    def per_grain(self, name: str) -> np.ndarray:
        """One of ACTIVE_FIELDS with a row for every grain (zeros out of the fluid's reach)."""
        if name not in ACTIVE_FIELDS:
            raise KeyError(f"{name!r} is not a field held per active grain: one of "
                           f"{', '.join(ACTIVE_FIELDS)}")
        field = getattr(self, name)
        out = np.zeros((len(self.near_fluid),) + field.shape[1:], dtype=field.dtype)
        out[self.active] = field
        return out

    # ---- lists ----------------------------------------------------------------------------
    def stale(self) -> bool:
        """The grain->fluid list holds every pair within 2h while the fluid's largest drift plus
        the grains' largest travel stays below the skin, and the grains keep their order."""
        system = self.sim.grains
        return (self.sim.drift + system.travel >= self.sim.skin_length
                or system.resorts != self.built_at_resort)

    def regenerate_bed(self) -> None:
        """Replace the bed boundary particles by those under the current resting grains, where
        the state is (coupling/bed.py: on a device, only the highest top and the counts of the
        rows kept come back)."""
        if self.bed_lattice is None:
            return
        backend = self.backend
        p = self.sim.particles
        g = self.sim.grains.grains
        if self.bed_pid_start is None:  # at the set-up or a restart: the state is on the host
            pid, kind = backend.host_values(p.pid), backend.host_values(p.kind)
            self.bed_pid_start = int(pid[kind != BED_WALL].max(initial=-1)) + 1
        self.surface = bed_surface(backend, self.bed_lattice, self.bed_columns, g.pos, g.radius,
                                   self.in_bed(), self.sim.time, self.hold)
        pos, pid = bed_particle_nodes(backend, self.surface, p.pos, p.kind, self.bed_pid_start)
        others = backend.empty(len(p), np.bool_)
        backend.flag_values(p.kind, BED_WALL, False, others)
        backend.take_rows(p, backend.nonzero_rows(others))
        rho0 = self.sim.case.fluid.rest_density
        n, full = len(pos), backend.full
        p.extend({"pos": pos, "vel": full((n, 3), 0.0, np.float64),
                  "rho": full(n, rho0, np.float64),
                  "mass": full(n, rho0 * self.bed_lattice.dx ** self.dim, np.float64),
                  "kind": full(n, BED_WALL, np.int8), "pid": pid, "pos_ref": pos,
                  "sediment_fraction": full(n, 0.0, np.float64),
                  "vel_prev": full((n, 3), 0.0, np.float64), "rho_prev": full(n, rho0, np.float64),
                  "body": full(n, -1, np.int16), "coupling_acc": full((n, 3), 0.0, np.float64)},
                 backend.stack_rows, full)

    def rebuild(self, grid, cell_start) -> None:
        """Grain->fluid list on the fluid's cell grid (just built, identity order), one row for
        each grain with a fluid particle within the fluid list's reach. Every step of it runs
        where the state is (on a device: no copy back but the two counts)."""
        p = self.sim.particles
        g = self.sim.grains.grains
        backend = self.backend
        identity = np.arange(len(p), dtype=np.int64)
        # rows only for the grains with fluid in reach (a quarter of the wall jet's bed): a
        # counting pass finds those with any particle in reach, their rows are filled, and the
        # rows without a fluid particle are dropped
        in_reach = np.zeros(len(g), dtype=np.int32)
        backend.fill_neighbor_table(
            g.pos, p.pos, grid.sorted_cells(identity, cell_start), self.cutoff, False,
            Pairs(np.zeros((len(g), 0), dtype=np.int32), in_reach))
        candidates = backend.nonzero_rows(in_reach)
        del in_reach
        self.table.table = np.zeros((0, self.table.capacity), dtype=np.int32)  # free the old rows
        self.table.build(backend.take(g.pos, candidates), p.pos, grid, identity, cell_start,
                         self.cutoff, exclude_self=False)
        kept = backend.nonzero_rows(
            backend.grains_near_fluid(self.table.table, self.table.counts, p.kind))
        if len(kept) < len(candidates):
            self.table.table = backend.take(self.table.table, kept)
            self.table.counts = backend.take(self.table.counts, kept)
        self.active = backend.take(candidates, kept)  # the only grains the coupling loops
        self.near_fluid = np.zeros(len(g), dtype=bool)  # visit; row n of the table is grain
        backend.mark_rows(self.near_fluid, self.active)  # active[n]
        self.sim.grains.travel = 0.0
        self.built_at_resort = self.sim.grains.resorts
        self._allocate(len(g), len(self.active))
        self.volume = g.volume
        self.volume_fs = fluid_side_volume(self.volume, self.slab, self.dim)
        self.porosity_due = True

    # ---- one fluid step -------------------------------------------------------------------
    def prepare_water(self) -> None:
        """At t = 0, before the first step: the paper's water is as the builders made it."""

    def update_fluid_porosity(self) -> None:
        """The fluid volume fraction at the SPH particles before each rates evaluation: the
        paper's water has none (eps = 1 throughout, the state's default)."""

    def resting(self) -> np.ndarray:
        """Grains held in the bed: fixed, or free with a contact and none on the Coulomb limit
        (laws.grain_at_rest)."""
        system = self.sim.grains
        at_rest = self.backend.empty(len(system.grains.kind), np.bool_)
        self.backend.grains_at_rest(system.grains.kind, system.contact_count,
                                    system.sliding_count, at_rest)
        return at_rest

    def in_bed(self) -> np.ndarray:
        """Grains that make the bed surface the fluid stands on (coupling.bed_rest_rule): the
        resting ones, or fixed ones and free ones in contact and slower than bed_rest_speed.
        About a fifth of a settled bed's grains have a contact on the Coulomb limit at any
        moment (the flushing's sand layer), so 'no-sliding' opens and closes holes in a bed
        that does not move; 'slow' does not (docs/model.md)."""
        if self.section.bed_rest_rule == "no-sliding":
            return self.resting()
        system = self.sim.grains
        slow = self.backend.empty(len(system.grains.kind), np.bool_)
        self.backend.slow_grains(system.grains.kind, system.contact_count, system.grains.vel,
                                 self.section.bed_rest_speed, slow)
        return slow

    def update_mobilised(self) -> None:
        """docs/paper_model.md 4.4: a grain is mobilised when a fluid particle lies within 2h
        (exposed) and it is free or yielding: no contact, or a contact on the Coulomb limit
        (coupling.mobilisation = 'sliding'), and with 'moving' only if it is also faster than
        coupling.mobilised_speed (a resting bed flickers on the limit without moving):
        laws.grain_mobilised."""
        system = self.sim.grains
        g = system.grains
        rule = MOBILISATION_RULES[self.section.mobilisation]
        self.backend.mobilised_grains(self.exposed, g.kind, system.contact_count,
                                      system.sliding_count, g.vel, rule,
                                      self.section.mobilised_speed, self.mobilised)

    def update(self) -> None:
        """Fields and forces at the grains from the fluid at the current time, the reaction on
        the fluid (the particles' coupling_acc) and alpha_s at the fluid particles. Every
        array it reads and writes stays where the backend keeps it (on a GPU: on the device),
        except where the paper model's grain sums or bed surface need the host."""
        sim = self.sim
        p = sim.particles
        system = sim.grains
        g = system.grains
        prm = sim.sph_params
        backend = self.backend
        # the bundles of this update, taken once (no array is replaced until it ends)
        fluid = p.arrays()
        fluid_pairs = sim.nbr.pairs()
        grain_pairs = self.table.pairs()
        fields = self.fields()
        if self.section.viscous_term:
            if self.fluid_laplacian.shape != p.vel.shape:
                self.fluid_laplacian = np.zeros_like(p.vel)
            backend.fluid_velocity_laplacian(fluid, fluid_pairs, sim.box, prm,
                                             self.fluid_laplacian)
        elif len(self.fluid_laplacian) != len(p):
            self.fluid_laplacian = np.zeros_like(p.vel)  # stays zero: the term is off
        backend.grain_fluid_fields(self.active, g.pos, fluid, self.fluid_laplacian,
                                   grain_pairs, sim.box, prm, self.params, fields,
                                   self.fit_scratch)
        backend.exposed_grains(self.active, self.fluid_neighbours, self.exposed)
        volume_fs = self.volume_fs
        if self._porosity_stale():
            self._grain_sums(volume_fs)
        self.drag_relaxation = backend.grain_fluid_forces(
            self.active, g.arrays(), self.volume, fields, self.grain_sum, self.params,
            self.forces())
        self.update_mobilised()
        returns = self.returns_to_fluid()
        backend.spread_reaction(self.active, self.force, self.volume, returns, fluid,
                                grain_pairs, fields, prm, self.params, p.coupling_acc)
        system.set_external_force(self.force)
        self._suspended_fraction(volume_fs, fluid, fluid_pairs, grain_pairs, fields)

    def _porosity_stale(self) -> bool:
        """The grain sums of the porosity are kept until the lists are rebuilt or a grain may
        have moved `coupling.porosity_refresh` d50 since they were taken (docs/model.md)."""
        system = self.sim.grains
        moved = system.travel - self.travel_at_porosity
        return self.porosity_due or moved >= self.section.porosity_refresh * self.d50

    def _grain_sums(self, volume_fs) -> None:
        """sum_{l != k} W_kl V_l for every grain with fluid in its list (a superset of the
        exposed ones that holds until the next rebuild)."""
        sim = self.sim
        system = sim.grains
        g = system.grains
        if self.section.porosity_sum == "lattice":
            self.backend.lattice_grain_sums(g.pos, volume_fs, self.near_fluid,
                                            sim.h / self.section.porosity_lattice_cells,
                                            sim.sph_params, system.domain(), self.grain_sum)
        else:
            grid, order, cell_start = self.backend.cell_sort(
                g.pos, SUPPORT * sim.h, system.domain_lo, system.domain_hi, system.periodic,
                self.dim)
            self.backend.grain_solid_sums(g.pos, volume_fs, self.near_fluid,
                                          grid.sorted_cells(order, cell_start), sim.sph_params,
                                          self.grain_sum)
        self.porosity_due = False
        self.travel_at_porosity = system.travel
        self.porosity_updates += 1

    def returns_to_fluid(self) -> np.ndarray:
        """Grains whose fluid force the fluid receives back (docs/paper_model.md 4.6): the free, exposed
        ones. Fixed grains are part of the fixed boundary, and so (with the bed boundary) are
        grains whose centre lies under the surface of the resting grains, inside what the
        fluid sees as solid (4.5): their reaction goes to the boundary. Only grains in the
        water exchange momentum with the fluid particles."""
        g = self.sim.grains.grains
        surface = NO_SURFACE
        if self.bed_lattice is not None and self.surface is not None:
            surface = self.surface.grid()
        self.backend.returning_grains(self.active, self.exposed, g.kind, g.pos, surface,
                                      self.returns)
        return self.returns

    def _suspended_fraction(self, volume_fs, fluid, fluid_pairs, grain_pairs, fields) -> None:
        sim = self.sim
        if len(self.volume_near) != len(fluid.pos):
            self.volume_near = (np.zeros(len(fluid.pos)), np.zeros(len(fluid.pos)))
        grains_all, grains_mobilised = self.volume_near  # overwritten
        self.backend.grain_volume_near_fluid(self.active, volume_fs, self.mobilised, grain_pairs,
                                             fields, grains_all, grains_mobilised)
        self.backend.suspended_fraction_field(fluid, fluid_pairs, sim.box, sim.sph_params,
                                              grains_all, grains_mobilised,
                                              fluid.sediment_fraction)

    def step_limit(self) -> float:
        """The fluid step holds the drag fixed: at most drag_step_factor x rho / zeta."""
        return self.section.drag_step_factor * self.drag_relaxation

    def plan_substeps(self, fluid_dt: float) -> float:
        """n = ceil(dt_f / dt_s) grain sub-steps of dt_f / n per fluid step (docs/paper_model.md 5); when the
        grain step is the larger one, the grains take the fluid step (n = 1)."""
        self.substeps = max(1, math.ceil(fluid_dt / self.grain_step * (1.0 - 1e-12)))
        return fluid_dt / self.substeps

    # ---- diagnostics ----------------------------------------------------------------------
    def total_momentum(self) -> np.ndarray:
        """Grains plus fluid (the fluid's per-unit-depth momentum times t in 2D)."""
        sim = self.sim
        p = sim.particles
        g = sim.grains.grains
        free = g.kind == FREE_GRAIN
        fluid = p.kind == FLUID
        grains = (g.mass[free, None] * g.vel[free]).sum(axis=0)
        water = (p.mass[fluid, None] * p.vel[fluid]).sum(axis=0) / self.fluid_side_scale
        return grains + water
