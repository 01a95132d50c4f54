"""The step by size class (dem/substeps.py, `dem.substepping = "by-size"`): fine grains take
their own sub-steps inside the coarse grains' step. Checked against the restitution law, the
conservation of momentum and energy, a single step at the fine step (a brute-force oracle) and
an exact restart."""
import numpy as np
import pytest

import sphdem
from sphdem.case.grain_builders import dem_params, grain_stepper
from sphdem.dem.substeps import BySize, SingleRate
from sphdem.dem.system import GrainSystem
from sphdem.dem.walls import PlaneWalls
from sphdem.state import Grains

COARSE_RADIUS = 0.425e-3  # the bed's d50 = 0.85 mm
FINE_RADIUS = 0.09e-3  # the paper's inflow, 0.18 mm
DENSITY = 2650.0


def mixture_case(*extra):
    return sphdem.load_case({"geometry": {"kind": "bed"}},
                            ["gravity.z=0", "case.dim=3", "grains.diameter=0.85e-3", *extra])


def system_for(case, grains, walls=None, mode="by-size"):
    """A GrainSystem stepped by size class, or at one step: the coarse step ('single-coarse',
    what the fine grains cannot take) or the fine step ('single-fine', the oracle)."""
    dt, stepper = grain_stepper(case, grains)
    assert isinstance(stepper, BySize)
    if mode == "single-fine":
        dt, stepper = dt / stepper.inner_steps, None
    elif mode == "single-coarse":
        stepper = None
    return GrainSystem(grains, dem_params(case), walls or PlaneWalls(), dt,
                       skin=0.5 * FINE_RADIUS, stepper=stepper)


def head_on(case, mode, speed=0.1):
    """A fine grain thrown at a free coarse grain at rest: (restitution, momentum error)."""
    grains = Grains.spheres([[0.0, 0.0, 0.0], [COARSE_RADIUS + FINE_RADIUS + 1e-6, 0.0, 0.0]],
                            [COARSE_RADIUS, FINE_RADIUS], DENSITY)
    grains.vel[1, 0] = -speed
    system = system_for(case, grains, mode=mode)
    system.prepare()
    momentum = (grains.mass[:, None] * grains.vel).sum(axis=0)
    while system.time < 2e-4:  # the contact lasts about 2e-5 s
        system.run(1)
    g = system.grains
    fine = int(np.argmin(g.radius))
    coarse = 1 - fine
    assert system.contact_count.sum() == 0, "still in contact"
    after = (g.mass[:, None] * g.vel).sum(axis=0)
    restitution = (g.vel[fine, 0] - g.vel[coarse, 0]) / speed
    return restitution, float(np.abs(after - momentum).max() / np.abs(momentum).max())


def test_a_fine_grain_rebounds_off_a_coarse_one_by_the_restitution_law():
    """e = 0.5 within 0.5% at dt_factor 0.01, the same e as the single step at the fine step
    (the oracle; both carry the step's own error: 0.4888 at 0.05, 0.4991 at 0.01, 0.5001 at
    0.002), momentum to round-off."""
    case = mixture_case("dem.restitution=0.5", "dem.friction=0", "dem.dt_factor=0.01")
    restitution, momentum_error = head_on(case, "by-size")
    assert restitution == pytest.approx(0.5, rel=0.005)
    assert momentum_error < 1e-13
    oracle, _ = head_on(case, "single-fine")
    assert restitution == pytest.approx(oracle, rel=1e-12)
    # the reason for the sub-steps: at the flume cases' dt_factor 0.2 the coarse grain's single
    # step is about 5 steps per contact, and the fine grain comes out faster than it went in
    flume_step = mixture_case("dem.restitution=0.5", "dem.friction=0", "dem.dt_factor=0.2")
    unstable, _ = head_on(flume_step, "single-coarse")
    assert abs(unstable) > 1.0
    assert abs(head_on(flume_step, "by-size")[0]) < 0.5


def mixture(seed, n_coarse=20, n_fine=150, size=4e-3, speed=1.0):
    """Coarse and fine grains at random, non-overlapping places in a closed cube of side
    `size`, with random velocities (standard deviation `speed` per axis)."""
    rng = np.random.default_rng(seed)
    radii = np.r_[np.full(n_coarse, COARSE_RADIUS), np.full(n_fine, FINE_RADIUS)]
    placed = []
    for r in radii:
        while True:
            p = rng.uniform(r, size - r, 3)
            if all(np.linalg.norm(p - q) > r + s for q, s in placed):
                placed.append((p, r))
                break
    grains = Grains.spheres(np.array([p for p, _ in placed]), radii, DENSITY)
    grains.vel[:] = rng.normal(0.0, speed, (len(radii), 3))
    walls = PlaneWalls()
    for axis, name in enumerate("xyz"):
        unit = np.eye(3)[axis]
        walls.add(name + "-", (0.0, 0.0, 0.0), unit)
        walls.add(name + "+", size * unit, -unit)
    return grains, walls


def test_an_undamped_mixture_keeps_its_energy():
    """Frictionless, undamped coarse and fine grains in a closed box, no gravity: over thousands
    of collisions of every kind (coarse-coarse in the slow part, fine-fine and fine-coarse in
    the fast part, the walls of both) the energy stays within 0.1% (the scheme is symplectic;
    2.1e-4 measured, 6.9e-5 at the single fine step)."""
    case = mixture_case("dem.normal_damping=0", "dem.friction=0")
    grains, walls = mixture(4)
    system = system_for(case, grains, walls)
    system.prepare()
    e0 = system.total_energy()
    worst = 0.0
    touching = 0
    for _ in range(50):
        system.run(40)
        touching += int(system.contact_count.sum())
        worst = max(worst, abs(system.total_energy() / e0 - 1.0))
    assert touching > 300  # about 12 contacts at any moment, each 2e-5 s long, over 3.7 ms
    assert worst < 1e-3, f"energy drifted by {worst:.2e}"


def test_a_restart_continues_the_step_by_size_exactly():
    """200 + 200 steps, and 200 + a checkpoint (state_arrays, restore) + 200, with contacts
    open at the checkpoint: the same state to the last bit (both parts of the forces and
    their springs are saved). (A run() ends on whole-step velocities, so 400 in one call
    differs from 200 + 200 in the last bit: one fused kick against two half-kicks.)"""
    case = mixture_case("dem.restitution=0.5")
    grains, walls = mixture(5)
    saved = grains.persistent_arrays()
    straight = system_for(case, Grains.from_persistent(saved), walls)
    straight.run(200)
    straight.run(200)
    first = system_for(case, Grains.from_persistent(saved), walls)
    first.run(200)
    assert first.stepper.fast.contacts.sum() > 0 and first.stepper.slow.contacts.sum() >= 0
    resumed = system_for(case, Grains.from_persistent(saved), walls)
    resumed.restore(first.state_arrays(), first.scalars())
    assert resumed.forces_current
    resumed.run(200)
    order_a = np.argsort(straight.grains.pid)
    order_b = np.argsort(resumed.grains.pid)
    assert np.array_equal(straight.grains.pos[order_a], resumed.grains.pos[order_b])
    assert np.array_equal(straight.grains.vel[order_a], resumed.grains.vel[order_b])


def test_one_size_class_is_the_single_step():
    """'by-size' with every grain of one class is the single step (no stepper of its own)."""
    case = mixture_case()
    grains = Grains.spheres([[0.0, 0.0, 0.0]], [COARSE_RADIUS], DENSITY)
    dt, stepper = grain_stepper(case, grains)
    assert stepper is None
    assert isinstance(GrainSystem(grains, dem_params(case), PlaneWalls(), dt,
                                  skin=1e-4).stepper, SingleRate)
