"""Verification of the locally averaged coupling (coupling.model = "averaged", issue 18): the
fluid's volume fraction against the packing's, flow through a fixed packed bed against Ergun
(1952) and the momentum of water plus grains against the impulse of gravity. Fully periodic
boxes: the water meets no wall (docs/validation.md says why the walled cases are not here yet)."""
import numpy as np
import pytest

from sphdem.case.schema import load_case
from sphdem.simulation import Simulation
from sphdem.state import FIXED_GRAIN, FLUID, FREE_GRAIN

WATER = 1000.0
VISCOSITY = 1e-3
DIAMETER = 0.3e-3
BOX = 0.0198  # 22 x 0.9 mm and 33 x 0.6 mm: a periodic box holds whole spacings


def ergun_pressure_gradient(porosity, superficial, d=DIAMETER, mu=VISCOSITY, rho=WATER):
    """Ergun (1952): dP/L = 150 mu (1 - eps)^2 U / (eps^3 d^2) + 1.75 rho (1 - eps) U^2 /
    (eps^3 d), U the superficial velocity (docs/analytic.md). Written here from the paper, not
    taken from the code's drag closures."""
    solid = 1.0 - porosity
    return (150.0 * mu * solid**2 * superficial / (porosity**3 * d**2)
            + 1.75 * rho * solid * superficial**2 / (porosity**3 * d))


def periodic_box(volume_fraction, gravity_x, gravity_z, sound_speed, extra=()):
    """Water and grains of 0.3 mm (a suspension lattice, jittered, seeded) filling a box of
    20 mm, periodic along x and z: no wall anywhere."""
    return load_case("hindered-settling", [
        "coupling.model=averaged", "geometry.walls=false", "geometry.suspension_height=1.0",
        f"geometry.box_width={BOX}", f"geometry.box_height={BOX}",
        f"geometry.volume_fraction={volume_fraction}", f"gravity.x={gravity_x}",
        f"gravity.z={gravity_z}", f"fluid.sound_speed={sound_speed}", *extra])


def packing_porosity(sim):
    g = sim.grains.grains
    slab = sim.coupling.slab
    return 1.0 - g.volume.sum() / slab / (BOX * BOX)


#: the packed bed's particle Reynolds numbers rho d U / mu (issue 18, bar 1)
BED_REYNOLDS = (0.1, 1.0, 10.0)
#: the packed bed's water spacing: h = 1.2 dx = 3.6 d (at the case's 0.6 mm, h = 2.4 d, each Re
#: reads +0.22-0.24% from Ergun against +0.13-0.21% here: docs/validation.md)
BED_SPACING = 0.9e-3


def body_force_for(reynolds, porosity=0.6):
    """The g_x whose force on the water, rho0 g_x, is Ergun's dP/L at U = Re mu / (rho d)."""
    return ergun_pressure_gradient(porosity, reynolds * VISCOSITY / (WATER * DIAMETER)) / WATER


@pytest.fixture(scope="module", params=BED_REYNOLDS, ids=lambda re: f"Re{re:g}")
def packed_bed(request):
    """Fixed grains at phi = 0.4 (eps = 0.6, the densest the suspension lattice holds),
    water driven through them by the body force that Ergun says gives the particle Reynolds
    number asked for, run to a steady flow."""
    sim = Simulation(periodic_box(0.4, body_force_for(request.param), 0.0, 7.0,
                                  [f"sph.dx={BED_SPACING}"]))
    sim.grains.grains.kind[:] = FIXED_GRAIN
    flux = []
    while sim.time < 0.012:
        sim.advance()
        p = sim.particles
        flux.append((sim.time, (p.mass * p.vel[:, 0]).sum() / (WATER * BOX * BOX)))
    return sim, np.array(flux), request.param


def test_fluid_porosity_inside_a_bed_is_the_packings(packed_bed):
    """The eps of the water's particles (a kernel sum of the grains over the mixture's volume)
    averages to the packing's 1 - sum V / (W H t) within 0.02."""
    sim, _, _ = packed_bed
    p = sim.particles
    measured = p.porosity[p.kind == FLUID].mean()
    assert measured == pytest.approx(packing_porosity(sim), abs=0.02)


def test_flow_through_a_fixed_bed_meets_ergun(packed_bed):
    """Steady superficial velocity U = sum m u_x / (rho0 W H) under the body force g_x: the
    force on the water per unit volume of bed, rho0 g_x, is Ergun's dP/L at U and the packing's
    porosity within 5%, at particle Reynolds numbers rho d U / mu of 0.1, 1 and 10 (at 10 the
    inertial term is 16% of Ergun's)."""
    sim, flux, asked = packed_bed
    late = flux[flux[:, 0] > 0.008, 1]
    assert np.ptp(late) < 0.02 * late.mean()  # steady
    superficial = late.mean()
    gx = sim.case.gravity.x
    reynolds = WATER * DIAMETER * superficial / VISCOSITY
    assert 0.8 * asked < reynolds < 1.25 * asked
    predicted = ergun_pressure_gradient(packing_porosity(sim), superficial)
    assert predicted == pytest.approx(WATER * gx, rel=0.05)


def test_momentum_of_water_and_grains_changes_by_gravity_alone():
    """Free grains (phi = 0.2) started at random speeds of up to 2 cm/s in a periodic box of
    water under gravity: drag and the pressure-gradient force pass between the phases, equal
    and opposite, and the total momentum changes by M g t alone, to 1e-10 of the impulse the
    phases exchanged."""
    sim = Simulation(periodic_box(0.2, 0.0, -9.81, 10.0))
    g = sim.grains.grains
    rng = np.random.default_rng(7)
    g.vel[:, [0, 2]] = rng.uniform(-0.02, 0.02, (len(g), 2))
    coupling = sim.coupling
    p = sim.particles
    mass = (p.mass[p.kind == FLUID].sum() / coupling.fluid_side_scale
            + g.mass[g.kind == FREE_GRAIN].sum())
    start_momentum = coupling.total_momentum().copy()
    start_time = sim.time
    exchanged = 0.0
    for _ in range(150):
        sim.advance()
        exchanged += np.abs(coupling.force).sum() * sim.last_dt
    change = coupling.total_momentum() - start_momentum
    impulse = mass * np.asarray(sim.gravity) * (sim.time - start_time)
    assert exchanged > 0.1 * np.abs(impulse).max()  # the phases do exchange momentum
    assert np.abs(change - impulse).max() < 1e-10 * exchanged


def test_the_paper_model_leaves_the_water_clear():
    """coupling.model = 'paper': eps = 1 at every particle, the superficial density is the
    density, and the pressure term is the paper's."""
    sim = Simulation(periodic_box(0.2, 0.0, -9.81, 10.0, ["coupling.model=paper"]))
    sim.advance()
    assert (sim.particles.porosity == 1.0).all()
    assert sim.sph_params.pressure_form == 0


def test_every_coupling_model_is_in_the_schema():
    from typing import get_args

    from sphdem.case.coupled_schema import CouplingSection
    from sphdem.coupling.models import COUPLING_MODELS

    assert set(get_args(CouplingSection.model_fields["model"].annotation)) == set(COUPLING_MODELS)


def layer_pressures(sim, heights, half_width):
    """Mean pressure of the fluid particles within half_width of each height, against the
    hydrostatic rho0 g (z_s - z) under the water's surface z_s (the top particle plus half a
    spacing), both at the layer's mean height."""
    p = sim.particles
    fluid = p.kind == FLUID
    surface = p.pos[fluid, 2].max() + 0.5 * sim.case.sph.dx
    gravity = abs(sim.case.gravity.z)
    rows = []
    for z in heights:
        layer = fluid & (np.abs(p.pos[:, 2] - z) < half_width)
        z_mean = p.pos[layer, 2].mean()
        rows.append((p.pressure[layer].mean(), WATER * gravity * (surface - z_mean)))
    return rows


@pytest.mark.long  # 10.3 min in a cold CI cache (session 15)
def test_still_water_over_a_saturated_bed_is_hydrostatic_in_its_pores():
    """The built-in still-water bed (2D; 0.85 mm sand, 15 mm bed under 40 mm of water, tank
    40 mm wide), averaged model, saturated, 1 s: the pore pressure at a quarter, half and three
    quarters of the bed's height within 2% of rho0 g (z_s - z), and no grain moved by 0.05 d50."""
    case = load_case("still-water-bed", ["coupling.model=averaged", "geometry.tank_width=0.04",
                                          "geometry.water_depth=0.04"])
    sim = Simulation(case)
    grains = sim.grains.grains
    start = {pid: pos.copy() for pid, pos in zip(grains.pid, grains.pos)}
    while sim.time < 1.0:
        sim.advance()
    bed = case.geometry.bed_height
    for measured, hydrostatic in layer_pressures(sim, [0.25 * bed, 0.5 * bed, 0.75 * bed],
                                                 0.5 * case.sph.dx):
        assert measured == pytest.approx(hydrostatic, rel=0.02)
    grains = sim.grains.grains
    moved = max(np.linalg.norm(pos - start[pid]) for pid, pos in zip(grains.pid, grains.pos))
    assert moved < 0.05 * case.grains.diameter
    assert sim.fluid_wall_corrections == 0
