"""The simulation state and its physics set-up: particles, parameters, neighbours, boundaries.
The order of a step is in step.py; outputs and the run loop in runner.py."""
import numpy as np

from .backends import backend_for
from .case.builders import empty_scene
from .case.registry import build_grain_scene, build_scene
from .case.schema import Case
from .neighbors import NeighborTable
from .sph.eos import tait_stiffness
from .sph.kernels import KERNEL_IDS, SUPPORT, kernel_normalisation
from .sph.params import (DIFFUSION_FORMS, PAIR_VISCOSITIES, PRESSURE_DENSITY_PRODUCT,
                         PRESSURE_DENSITY_SQUARED, STRESS_OPERATORS, VISCOUS_OPERATORS,
                         WALL_BODY_ALL, WALL_BODY_GRAVITY, YIELD_MODELS, RheologyParams,
                         SphParams)
from .sph.checks import (DRAINED, ESCAPED, FACE_CLOSED, FACE_OUTFLOW, FACE_UNCHECKED, OUTFLOW,
                         STAYS, OutflowCheck)
from .state import FLUID
from .step import InstabilityError, advance
from .timers import PhaseTimers

#: relative mass error above which the conservation guard stops a run (masses are constant per
#: particle, so only round-off in the sums is expected)
MASS_TOLERANCE = 1e-10
#: how far behind a wall's face, in particle spacings, water may go before the wall guard acts:
#: the first layer of boundary particles stands half a spacing behind the face
GUARD_ALLOWANCE = 0.5

FACES = {(0, -1): "x-", (0, 1): "x+", (1, -1): "y-", (1, 1): "y+", (2, -1): "z-", (2, 1): "z+"}


class Simulation:
    """A fluid simulation built from a validated case."""

    def __init__(self, case: Case):
        self.case = case
        self.scene = build_scene(case) if case.has_fluid else empty_scene()
        self.grain_scene = build_grain_scene(case) if case.has_grains else None
        self.grains = self.grain_scene.system if self.grain_scene else None
        self.particles = self.scene.particles
        self.dim = case.case.dim
        self.h = case.smoothing_length
        self.sound_speed = self.scene.sound_speed
        self.gravity = np.array(case.gravity_vector(), dtype=float) + self.scene.body_force
        self.domain_lo = self.scene.domain_lo.astype(float)
        self.domain_hi = self.scene.domain_hi.astype(float)
        self.periodic = self.scene.periodic
        self.box = np.where(self.periodic, self.domain_hi - self.domain_lo, 0.0)
        # a grains-only case has no fluid: its [sph] section is not used (nor checked)
        self.sph_params = self._sph_params() if case.has_fluid else None
        self.rheology_params = self._rheology_params()
        # the coupling feeds alpha_s into mu_mix (Eq. 16), so a coupled case always needs it
        self.needs_viscosity_pass = case.has_fluid and (
            self.sph_params.viscous_operator in STRESS_OPERATORS or case.rheology.model == "bingham"
            or case.is_coupled)
        self.particles.viscosity[:] = case.fluid.viscosity
        self.cutoff = SUPPORT * self.h * (1.0 + case.sph.skin)
        self.skin_length = SUPPORT * self.h * case.sph.skin
        self.backend = backend_for(case)  # the loops every phase calls
        self.nbr = NeighborTable(fill=self.backend.fill_neighbor_table)
        self.wall_acc = np.zeros((len(self.particles), 3))
        self.time = 0.0
        self.step = 0
        self.last_dt = 0.0
        self.last_limits = None
        self.max_speed = 0.0
        self.drift = np.inf  # forces the first build
        self.outflow_mass = 0.0
        self.outflow_count = 0
        self.drained_mass = 0.0  # water the drains took (leaked under or past a floor)
        self.drained_count = 0
        self.fluid_wall_corrections = 0  # by the wall guard (guard_walls), over the run
        self.outflow_check = self._outflow_check()
        self._leaving_codes = np.zeros(0, dtype=np.int8)
        self._guard_flags = np.zeros(0, dtype=np.uint8)
        self.rebuilds = 0
        self.timers = PhaseTimers()
        fluid = self.particles.kind == FLUID
        self.initial_fluid_mass = float(self.particles.mass[fluid].sum())
        self.initial_fluid_count = int(fluid.sum())
        self.initial_grain_count = len(self.grains.grains) if self.grains is not None else 0
        self.on_failure = None  # set by the runner: saves the last good state
        self.fault = None  # test hook: (step, callable) injected after the rates
        self.coupling = self._coupling() if case.is_coupled else None
        if self.coupling is not None:
            self.coupling.prepare_water()  # the averaged model's water takes its fraction
            self.initial_fluid_mass = float(self.particles.mass[self.particles.fluid].sum())

    # ---- parameters ---------------------------------------------------------------------
    def _sph_params(self) -> SphParams:
        c = self.case
        kernel_id = KERNEL_IDS[c.sph.kernel]
        g = self.gravity
        averaged = c.is_coupled and c.coupling.model == "averaged"
        return SphParams(
            kernel_id=kernel_id, h=self.h, alpha_d=kernel_normalisation(kernel_id, self.h, self.dim),
            rest_density=c.fluid.rest_density,
            stiffness_b=tait_stiffness(self.sound_speed, c.fluid.rest_density, c.fluid.eos_exponent),
            eos_exponent=c.fluid.eos_exponent, sound_speed=self.sound_speed,
            background_pressure=c.fluid.background_pressure,
            diffusion_form=DIFFUSION_FORMS[c.sph.density_diffusion], delta=c.sph.delta,
            artificial_alpha=c.sph.artificial_viscosity,
            viscous_operator=VISCOUS_OPERATORS[c.sph.viscous_operator],
            gx=float(g[0]), gy=float(g[1]), gz=float(g[2]),
            pressure_form=PRESSURE_DENSITY_PRODUCT if averaged else PRESSURE_DENSITY_SQUARED,
            wall_body_force=WALL_BODY_ALL if averaged else WALL_BODY_GRAVITY,
            pair_viscosity=PAIR_VISCOSITIES[c.sph.pair_viscosity])

    def _rheology_params(self) -> RheologyParams:
        r = self.case.rheology
        model = "none" if r.model == "newtonian" else r.yield_stress_model
        return RheologyParams(plastic_viscosity=self.case.fluid.viscosity,
                              yield_model=YIELD_MODELS[model], yield_stress=r.yield_stress,
                              regularisation=r.regularisation, cohesion=r.cohesion,
                              friction_coefficient=r.friction_coefficient,
                              max_viscosity=r.max_viscosity or 0.0)

    def _coupling(self):
        from .coupling.bed import BedLattice
        from .case.records import coupling_record
        from .coupling.models import coupling_model

        info = self.grain_scene.info
        lattice = None
        if "bed_top" in info:
            dx = self.case.sph.dx
            x_range = info.get("bed_x_range", (-np.inf, np.inf))
            origin_x = x_range[0] if np.isfinite(x_range[0]) else 0.0
            lattice = BedLattice(origin=np.array([origin_x, 0.0, info["bed_top"]]), dx=dx,
                                 layers=self.case.sph.wall_layers,
                                 floor_z=info.get("bed_floor", 0.0),
                                 tolerance=self.case.grains.diameter, dim=self.dim,
                                 x_range=tuple(x_range))
        return coupling_model(self.case.coupling.model)(self, self.case.coupling, lattice,
                                                        coupling_record(self.case))

    # ---- neighbours ---------------------------------------------------------------------
    def neighbours_stale(self) -> bool:
        """The Verlet list holds every pair within 2h while no two particles can have closed
        the skin: 2 * (accumulated max displacement) < skin."""
        return 2.0 * self.drift >= self.skin_length or (
            self.coupling is not None and self.coupling.stale())

    def rebuild_neighbours(self) -> None:
        """Sort the particles by cell (every array: neighbours in memory are neighbours in
        space) and rebuild the lists, where the state is (a device backend's sort and re-sort
        run there; the coupling's rebuild brings the state to the host itself)."""
        if self.coupling is not None:
            self.coupling.regenerate_bed()
            self.wall_acc = self.backend.full((len(self.particles), 3), 0.0, np.float64)
        p = self.particles
        grid, order, cell_start = self.backend.cell_sort(p.pos, self.cutoff, self.domain_lo,
                                                         self.domain_hi, self.periodic, self.dim)
        self.backend.take_rows(p, order)
        identity = np.arange(len(p), dtype=np.int64)
        self.nbr.build(p.pos, p.pos, grid, identity, cell_start, self.cutoff, exclude_self=True)
        if self.coupling is not None:
            self.coupling.rebuild(grid, cell_start)
        self.drift = 0.0
        self.rebuilds += 1

    # ---- boundaries ---------------------------------------------------------------------
    def move_boundaries(self, t: float) -> None:
        p = self.particles
        for body, motion in self.scene.motions.items():
            self.backend.move_body(p.pos, p.vel, p.pos_ref, p.body, body,
                                   np.asarray(motion.offset(t), dtype=float),
                                   np.asarray(motion.velocity(t), dtype=float))

    def boundary_speed(self) -> float:
        speeds = [np.linalg.norm(m.velocity(self.time)) for m in self.scene.motions.values()]
        return max(speeds, default=0.0)

    def remove_outflow(self) -> None:
        """Fluid beyond an outflow face, or inside one of the scene's drains, is removed and
        counted; fluid beyond any other face of the domain has escaped, which stops the run.
        Where the state is (sph/checks.particle_leaving per particle): a step whose water all
        stays copies back four counts, and a removal two masses and a count."""
        p = self.particles
        if not self.scene.drains and self._fluid_inside():
            return
        backend = self.backend
        if len(self._leaving_codes) != len(p):
            self._leaving_codes = backend.empty(len(p), np.int8)
        codes = self._leaving_codes
        _, drained, outflow, escaped = backend.mark_leaving(p.pos, p.kind, self.outflow_check,
                                                            codes)
        if escaped:
            self.state_on_host()
            i = int(np.flatnonzero(codes == ESCAPED)[0])
            self.fail(f"fluid particle {int(p.pid[i])} escaped the domain through face "
                      f"{self._escape_face(p.pos[i])} at x = {p.pos[i].round(6).tolist()} "
                      f"(t = {self.time:.6g} s, step {self.step})")
        if drained:  # leaked past the floor's edge: counted apart from the outflow
            self.drained_mass += backend.leaving_mass(codes, p.mass, DRAINED)
            self.drained_count += drained
        if outflow:
            self.outflow_mass += backend.leaving_mass(codes, p.mass, OUTFLOW)
            self.outflow_count += outflow
        if drained or outflow:
            stays = backend.empty(len(p), np.bool_)
            backend.flag_values(codes, STAYS, True, stays)
            backend.take_rows(p, backend.nonzero_rows(stays))
            self.wall_acc = backend.full((len(p), 3), 0.0, np.float64)
            self.drift = np.inf  # indices changed: rebuild before the next step

    def _outflow_check(self) -> OutflowCheck:
        """The drains and the faces as the outflow check takes them (sph/checks.OutflowCheck)."""
        faces = np.full((3, 2), FACE_UNCHECKED, dtype=np.int8)
        for axis in ((0, 2) if self.dim == 2 else (0, 1, 2)):
            for side in range(2):
                if not self.periodic[axis]:
                    outflow = FACES[(axis, 2 * side - 1)] in self.scene.outflow_faces
                    faces[axis, side] = FACE_OUTFLOW if outflow else FACE_CLOSED
        drains = self.scene.drains
        drain_lo = np.array([lo for lo, _ in drains], dtype=np.float64).reshape(-1, 3)
        drain_hi = np.array([hi for _, hi in drains], dtype=np.float64).reshape(-1, 3)
        return OutflowCheck(drain_lo, drain_hi, faces, self.domain_lo, self.domain_hi)

    def _escape_face(self, x) -> str:
        """The closed face a particle at x escaped through (particle_leaving's order)."""
        for (axis, side), name in FACES.items():
            beyond = x[axis] < self.domain_lo[axis] if side < 0 else x[axis] > self.domain_hi[axis]
            if beyond and self.outflow_check.faces[axis, (side + 1) // 2] == FACE_CLOSED:
                return name
        return "?"

    def _fluid_inside(self) -> bool:
        """Whether the fluid's bounding box lies inside the domain along every open axis."""
        lo, hi = np.empty(3), np.empty(3)
        self.backend.fluid_bounds(self.particles.pos, self.particles.kind, lo, hi)
        axes = (0, 2) if self.dim == 2 else (0, 1, 2)
        return all(self.periodic[a] or (lo[a] >= self.domain_lo[a] and hi[a] <= self.domain_hi[a])
                   for a in axes)

    def state_on_host(self) -> None:
        """Bring the state back to the host's arrays (a GPU backend holds it on the device
        between steps): before host code reads it or changes it (outputs, checkpoints,
        failures)."""
        self.backend.to_host()

    def guard_walls(self) -> None:
        """The water's wall guard (sph/wall_guard.py) on the solid faces of the grains' walls
        (the flume's floors and end walls), as deep as the boundary layers."""
        walls = self.grains.walls if self.grains is not None else None
        if walls is None or not self.case.sph.wall_guard or not walls.solid.any():
            return
        p = self.particles
        if len(self._guard_flags) != len(p):
            self._guard_flags = np.zeros(len(p), dtype=np.uint8)
        depth = self.case.sph.wall_layers * self.case.sph.dx
        self.fluid_wall_corrections += self.backend.keep_fluid_out_of_walls(
            p.arrays(), walls.arrays(), walls.solid, GUARD_ALLOWANCE * self.case.sph.dx, depth,
            self._guard_flags)

    # ---- stepping and failures ----------------------------------------------------------
    def advance(self) -> float:
        return advance(self)

    def fault_hook(self) -> None:
        if self.fault is not None and self.step == self.fault[0]:
            self.fault[1](self)

    def fail(self, message: str) -> None:
        self.state_on_host()
        if self.on_failure is not None:
            message += self.on_failure(message)
        raise InstabilityError(message)

    def check_conservation(self) -> None:
        """The guard run at every output: fluid mass plus outflow equals the initial mass, every
        fluid particle is present or counted as outflow, and no grain was lost."""
        p = self.particles
        fluid = p.kind == FLUID
        mass = float(p.mass[fluid].sum()) + self.outflow_mass + self.drained_mass
        if abs(mass - self.initial_fluid_mass) > MASS_TOLERANCE * max(self.initial_fluid_mass, 1e-300):
            self.fail(f"mass is not conserved: fluid + outflow + drained = {mass:.12g} kg against "
                      f"{self.initial_fluid_mass:.12g} kg at the start (t = {self.time:.6g} s, "
                      f"step {self.step})")
        count = int(fluid.sum()) + self.outflow_count + self.drained_count
        if count != self.initial_fluid_count:
            self.fail(f"fluid particles were lost: {count} present or out against "
                      f"{self.initial_fluid_count} at the start (t = {self.time:.6g} s)")
        if self.grains is not None and len(self.grains.grains) != self.initial_grain_count:
            self.fail(f"grains were lost: {len(self.grains.grains)} against "
                      f"{self.initial_grain_count} at the start (t = {self.time:.6g} s)")

    def check_grains(self) -> None:
        """Stop on a non-finite grain state or a grain outside the domain."""
        system = self.grains
        g = system.grains
        i = self.backend.first_non_finite(g.pos, g.vel)
        if i >= 0:
            self.state_on_host()  # the message reads the grain (a GPU backend holds it)
            self.fail(f"non-finite value (NaN or inf) at grain {int(g.pid[i])}, t = "
                      f"{self.time:.6g} s, step {self.step}: the grain step dem.dt may be too "
                      "large for the contact stiffness")
        i = self.backend.first_outside(g.pos, system.domain_lo, system.domain_hi)
        if i >= 0:
            self.state_on_host()
            self.fail(f"grain {int(g.pid[i])} escaped the domain at x = "
                      f"{g.pos[i].round(6).tolist()} (t = {self.time:.6g} s, step {self.step})")

    def fail_non_finite(self) -> None:
        self.state_on_host()
        p = self.particles
        bad = ~(np.isfinite(p.acc).all(axis=1) & np.isfinite(p.drho) & np.isfinite(p.vel).all(axis=1))
        i = int(np.flatnonzero(bad & (p.kind == FLUID))[0]) if (bad & (p.kind == FLUID)).any() else 0
        self.fail(f"non-finite value (NaN or inf) at fluid particle {int(p.pid[i])}, "
                  f"x = {p.pos[i].round(6).tolist()}, t = {self.time:.6g} s, step {self.step}")

    # ---- state for checkpoints ----------------------------------------------------------
    def rebuild_lists_as_a_restart_would(self) -> None:
        """After a checkpoint: re-sort and rebuild the neighbour lists now, as a run restarted
        from that checkpoint must. Both runs then sum in the same order, so a restart is
        bit-identical to the run that went on."""
        self.drift = np.inf
        if self.grains is not None:
            self.grains.rebuild(resort=True)  # as restore() does

    def state_scalars(self) -> dict:
        scalars = {"time": self.time, "step": self.step, "last_dt": self.last_dt,
                   "outflow_mass": self.outflow_mass, "outflow_count": self.outflow_count,
                   "drained_mass": self.drained_mass, "drained_count": self.drained_count,
                   "fluid_wall_corrections": self.fluid_wall_corrections}
        if self.grains is not None:
            scalars.update(self.grains.scalars())
        return scalars

    def state_arrays(self) -> dict:
        arrays = {"sph": self.particles.persistent_arrays()}
        if self.grains is not None:
            arrays["grains"] = self.grains.state_arrays()
        if self.coupling is not None and self.coupling.hold is not None:
            arrays["bed_hold"] = self.coupling.hold.state()
        return arrays

    def restore(self, arrays: dict, scalars: dict) -> None:
        from .state import SphParticles

        self.particles = SphParticles.from_persistent(arrays["sph"])
        self.particles.viscosity[:] = self.case.fluid.viscosity
        self.scene.particles = self.particles
        self.wall_acc = np.zeros((len(self.particles), 3))
        self.time = float(scalars["time"])
        self.step = int(scalars["step"])
        self.last_dt = float(scalars["last_dt"])
        self.outflow_mass = float(scalars["outflow_mass"])
        self.outflow_count = int(scalars["outflow_count"])
        self.drained_mass = float(scalars.get("drained_mass", 0.0))
        self.drained_count = int(scalars.get("drained_count", 0))
        self.fluid_wall_corrections = int(scalars.get("fluid_wall_corrections", 0))
        self.drift = np.inf
        if self.grains is not None:
            self.grains.restore(arrays["grains"], scalars)
        if self.coupling is not None and self.coupling.hold is not None and "bed_hold" in arrays:
            self.coupling.hold.restore(arrays["bed_hold"])

    @property
    def n_fluid(self) -> int:
        return int((self.particles.kind == FLUID).sum())
