"""One fluid step: the ONLY place where the order of the phases is written.

    neighbours (when the Verlet skin is used up) -> rates at t_n -> time step -> integration
    (symplectic: predictor -> rates at t_n + dt/2 -> corrector) -> outflow and escape checks

where "rates" is: boundary motion -> the fluid's volume fraction (averaged coupling)
-> equation of state -> boundary extrapolation -> strain rate and viscosity -> continuity and
momentum.

A coupled case (coupling/) adds, after the rates at t_n: fields and fluid forces at the grains
-> their reaction on the fluid (held fixed through the fluid step) -> alpha_s; and after the fluid
integration: n = ceil(dt_f / dt_s) grain sub-steps of dt_f / n with the fluid forces frozen.

A grains-only case has no fluid step: one step is dem.substeps_per_call grain sub-steps of
GrainSystem.run (velocity Verlet: half kick + drift -> walls -> Verlet list -> contact, wall and
bond forces -> half kick), followed by the grain checks (non-finite state, escape).
"""
import numpy as np

from .timestep import fluid_step_limits

#: every this many steps the Verlet scheme takes an Euler step (DualSPHysics' default, 40)
VERLET_EULER_PERIOD = 40


class InstabilityError(RuntimeError):
    """The run cannot go on; the message says which particle, where and when."""


def evaluate_rates(sim, t: float) -> None:
    """d rho/dt and dv/dt of the fluid at time t, for the current positions."""
    sim.move_boundaries(t)
    if sim.coupling is not None:
        sim.coupling.update_fluid_porosity()  # eps at the current positions (averaged model)
    backend = sim.backend
    fluid = sim.particles.arrays()
    pairs = sim.nbr.pairs()
    prm = sim.sph_params
    backend.fluid_pressure(fluid, prm)
    backend.wall_state(fluid, pairs, sim.box, sim.wall_acc, prm)
    if sim.needs_viscosity_pass:
        backend.strain_rate_and_viscosity(fluid, pairs, sim.box, prm, sim.rheology_params)
    backend.fluid_rates(fluid, pairs, sim.box, prm)


def advance_grains_only(sim) -> float:
    """A grains-only case: one step is dem.substeps_per_call grain sub-steps."""
    system = sim.grains
    count = sim.case.dem.substeps_per_call
    with sim.timers("grains"):
        system.run(count)
        sim.fault_hook()
        sim.check_grains()
    sim.time = system.time
    sim.step += count
    sim.last_dt = system.dt
    sim.max_speed = system.max_speed
    return count * system.dt


def _integrate_fluid(sim, dt: float) -> None:
    """The fluid over dt: one Verlet update, or the symplectic predictor, the rates at
    t + dt/2 (the coupling's reaction held fixed) and the corrector."""
    p = sim.particles
    timers = sim.timers
    backend = sim.backend
    if sim.case.time.scheme == "verlet":
        with timers("integration"):
            euler = sim.step % VERLET_EULER_PERIOD == 0
            backend.integrate_fluid(p.arrays(), p.saved_level(), dt, euler, sim.domain_lo,
                                    sim.box)
        return
    with timers("integration"):
        backend.symplectic_predict(p.arrays(), p.saved_level(), dt, sim.domain_lo, sim.box)
    with timers("fluid rates"):
        evaluate_rates(sim, sim.time + 0.5 * dt)
    with timers("integration"):
        if sim.coupling is not None:
            # the grains' reaction stays fixed through the step
            backend.add_acceleration(p.acc, p.coupling_acc)
        if backend.first_non_finite(p.acc, p.vel) >= 0:
            sim.fail_non_finite()
        backend.symplectic_correct(p.arrays(), p.saved_level(), dt, sim.domain_lo, sim.box)


def advance(sim) -> float:
    """Advance `sim` by one fluid step (with its grain sub-steps); returns the step taken."""
    if not sim.case.has_fluid:
        return advance_grains_only(sim)
    p = sim.particles
    timers = sim.timers
    coupling = sim.coupling
    with timers("neighbours"):
        if sim.neighbours_stale():
            sim.rebuild_neighbours()
    with timers("fluid rates"):
        evaluate_rates(sim, sim.time)
    if coupling is not None:
        with timers("coupling"):
            coupling.update()
            sim.backend.add_acceleration(p.acc, p.coupling_acc)
    with timers("integration"):
        sim.fault_hook()
        a_max, v_max, nu_max = sim.backend.fluid_extrema(p.acc, p.vel, p.viscosity, p.rho,
                                                           p.kind)
        if not (np.isfinite(a_max) and np.isfinite(v_max)):
            sim.fail_non_finite()
        limits = fluid_step_limits(sim.h, sim.case.time.cfl, a_max, v_max, sim.sound_speed, nu_max)
        if coupling is not None:
            limits.drag = coupling.step_limit()
        dt = limits.dt
        if dt < sim.case.time.dt_floor:
            sim.fail(f"the time step collapsed to {dt:.3g} s (below time.dt_floor = "
                     f"{sim.case.time.dt_floor:g} s), limited by the {limits.limiting} limit "
                     f"(max |a| = {a_max:.3g} m/s^2, max |u| = {v_max:.3g} m/s), "
                     f"at t = {sim.time:.6g} s, step {sim.step}")
    _integrate_fluid(sim, dt)
    with timers("integration"):
        sim.guard_walls()
    if coupling is not None:
        with timers("grains"):
            sim.grains.dt = coupling.plan_substeps(dt)
            try:
                sim.grains.run(coupling.substeps)
            except ValueError as err:  # a grain flew off: the cell grid cannot hold it
                sim.check_grains()
                sim.fail(f"the grain sub-steps failed at t = {sim.time:.6g} s, step "
                         f"{sim.step}: {err}")
            sim.check_grains()
    sim.time += dt
    sim.step += 1
    sim.last_dt = dt
    sim.last_limits = limits
    sim.max_speed = v_max
    sim.drift += dt * max(v_max, sim.boundary_speed())
    with timers("neighbours"):
        sim.remove_outflow()
    return dt
