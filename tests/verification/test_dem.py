"""DEM verification: restitution and contact time, energy, incline, bonds, beds, column collapse."""
import csv
import math

import numpy as np
import pytest

import sphdem
from sphdem.case.grain_builders import dem_params
from sphdem.case.registry import build_grain_scene
from sphdem.dem.laws import contact_duration, dashpot_coefficient, restitution_damping_factor
from sphdem.dem.packing import POROSITY_RANGE
from sphdem.dem.system import GrainSystem
from sphdem.io.series import read_series_columns
from sphdem.dem.walls import PlaneWalls
from sphdem.state import FIXED_GRAIN, Grains

G = 9.81


def series(out):
    with open(out / "series.csv") as f:
        return list(csv.DictReader(f))


@pytest.mark.parametrize("e", [0.3, 0.6, 0.9])
def test_normal_impact_restitution_and_contact_time(run_case, e):
    speed = 0.5
    summary, out = run_case("grain-impact", "gravity.z=0", f"dem.restitution={e}",
                            f"geometry.impact_speed={speed}", "geometry.drop_height=1e-5",
                            "dem.dt_factor=0.002", "time.end=4e-4", "time.output_interval=1e-4")
    final = summary["final"]
    case = sphdem.load_case("grain-impact")
    r = 0.5 * case.grains.diameter
    m = case.grains.density * 4 / 3 * math.pi * r**3
    k = case.dem.normal_stiffness
    gamma = dashpot_coefficient(restitution_damping_factor(e), m, k)
    assert final["grain_vz"] / speed == pytest.approx(e, rel=0.01)
    assert final["contact_time"] == pytest.approx(contact_duration(m, k, gamma), rel=0.02)


def test_energy_is_conserved_over_10000_collisions():
    """Frictionless, undamped grains in a closed box: total energy drifts < 0.1%."""
    rng = np.random.default_rng(2)
    case = sphdem.load_case({"geometry": {"kind": "bed"}},
                            ["dem.normal_damping=0", "dem.friction=0", "gravity.z=0",
                             "case.dim=2"])
    r = 0.5e-3
    n_side = 20
    spacing = 4 * r
    x = (np.arange(n_side) + 0.5) * spacing
    pos = np.array([[a, 0.0, b] for a in x for b in x])
    grains = Grains.spheres(pos, np.full(len(pos), r), 2650.0)
    grains.vel[:, [0, 2]] = rng.normal(0.0, 0.5, (len(pos), 2))
    size = n_side * spacing
    walls = PlaneWalls()
    for name, point, normal in (("floor", (0, 0, 0), (0, 0, 1)), ("top", (0, 0, size), (0, 0, -1)),
                                ("x-", (0, 0, 0), (1, 0, 0)), ("x+", (size, 0, 0), (-1, 0, 0))):
        walls.add(name, point, normal)
    prm = dem_params(case)
    m = grains.mass[0]
    dt = 0.02 * contact_duration(0.5 * m, prm.normal_stiffness, 0.0)
    system = GrainSystem(grains, prm, walls, dt, skin=0.5 * r)
    system.prepare()
    e0 = system.total_energy()
    tc_pair = contact_duration(0.5 * m, prm.normal_stiffness, 0.0)
    tc_wall = contact_duration(m, prm.normal_stiffness, 0.0)
    collisions = 0.0
    block = 10
    worst = 0.0
    while collisions < 10_000:
        system.run(block)
        # every linear contact lasts exactly t_c: contact-time / t_c counts the collisions
        wall_contacts = int((system.wall_contact_age > 0).sum())
        pair_contacts = 0.5 * (system.contact_count.sum() - wall_contacts)
        collisions += block * dt * (pair_contacts / tc_pair + wall_contacts / tc_wall)
        worst = max(worst, abs(system.total_energy() / e0 - 1.0))
    assert worst < 1e-3, f"energy drifted by {worst:.2e} over {collisions:.0f} collisions"


@pytest.mark.parametrize("angle,friction,rotation,expected", [
    (20.0, 0.6, False, "stick"),
    (40.0, 0.3, False, "slide"),
    (50.0, 0.2, True, "slide"),  # tan(50) > 3.5 mu: slides while it spins up
    (20.0, 0.6, True, "roll"),
])
def test_incline(run_case, angle, friction, rotation, expected):
    summary, _ = run_case("incline", f"geometry.angle={angle}", f"dem.friction={friction}",
                          f"dem.rotation={str(rotation).lower()}", "time.end=0.05")
    a = summary["final"]["grain_ax"]
    theta = math.radians(angle)
    if expected == "stick":
        assert abs(a) < 1e-3 * G
        assert abs(summary["final"]["grain_s"]) < 1e-6
        return
    analytic = (G * (math.sin(theta) - friction * math.cos(theta)) if expected == "slide"
                else 5.0 / 7.0 * G * math.sin(theta))
    assert a == pytest.approx(analytic, rel=0.02)


def test_bond_breaks_at_its_strength_and_not_before():
    strength = 2.0e-3
    case = sphdem.load_case({"geometry": {"kind": "bed"}},
                            ["gravity.z=0", f"bonds.normal_strength={strength}",
                             "bonds.shear_strength=1.0", "case.dim=3"])
    r = 0.5e-3
    grains = Grains.spheres([[0, 0, 0], [2 * r, 0, 0]], [r, r], 2650.0, kind=[FIXED_GRAIN, 0])
    prm = dem_params(case)
    system = GrainSystem(grains, prm, PlaneWalls(), 0.02 * contact_duration(
        grains.mass[1], prm.bond_normal_stiffness, 0.0), skin=0.2 * r)
    assert system.create_bonds(1e-9) == 1
    ramp = strength / 0.02  # the pull grows to the strength in 0.02 s (quasi-static)
    pulled = int(np.flatnonzero(system.grains.kind == 0)[0])
    while system.intact_bonds:
        force = ramp * system.time
        assert force < 1.5 * strength, "the bond never broke"
        before = force
        system.grains.external_force[pulled, 0] = force
        system.run(10)
        if system.intact_bonds:
            assert before < 1.01 * strength
    assert system.broken_bonds == 1
    assert before == pytest.approx(strength, rel=0.01)  # not before 0.99 of it, nor after 1.01
    assert system.broken_tension.max() == pytest.approx(strength, rel=0.01)
    system.run(2000)
    assert system.intact_bonds == 0  # broken for good, though the grains meet again


BEDS = {
    "2d": ["geometry.bed_length=0.03", "geometry.bed_height=0.01"],
    # longer than 2 tiles: rained as a periodic tile 10 d50 long, repeated and settled again
    "2d-tiled": ["geometry.bed_length=0.025", "geometry.bed_height=0.008",
                 "bed.tile_length=10"],
    "3d": ["case.dim=3", "geometry.bed_length=0.008", "geometry.bed_height=0.006",
           "geometry.bed_depth=0.006"],
}


#: the 3D bed took 2.6 min in a cold CI cache, the tiled 2D one 44 s (session 15): -m long
@pytest.mark.parametrize("label", [label if label == "2d" else
                                   pytest.param(label, marks=pytest.mark.long) for label in BEDS])
def test_deposited_bed_is_at_rest_with_promised_porosity(label):
    overrides = ["grains.diameter_spread=0.2"] + BEDS[label]
    dim = 3 if label == "3d" else 2
    case = sphdem.load_case("bed", overrides)
    scene = build_grain_scene(case)
    lo, hi = POROSITY_RANGE[dim]
    assert lo <= scene.info["porosity"] <= hi
    assert not scene.info["bed_from_cache"]
    system = scene.system
    built = system.grains.pos[np.argsort(system.grains.pid)].copy()
    system.run(2000)  # the case's own laws, no settling damping: it stays at rest
    assert system.speeds().max() < case.bed.rest_speed
    again = build_grain_scene(case)
    assert again.info["bed_from_cache"]
    cached = again.system.grains
    np.testing.assert_array_equal(cached.pos[np.argsort(cached.pid)], built)


#: Lube et al. (2005) give (L_inf - L0)/L0 = 1.2 a with scatter. One 2D column of ~600 grains
#: scatters by 3-8% (one standard deviation) from seed to seed, so the test takes the mean of
#: SEEDS columns; the tolerance and its reasons are in docs/validation.md (column collapse).
RUNOUT_TOLERANCE = 0.25
SEEDS = (1, 2, 3, 4, 5, 6)


@pytest.mark.long  # six columns; session 14's CI ran out of time in this file
def test_column_collapse_runout_against_lube(run_case):
    from sphdem.analysis.references import lube_runout_ratio

    case = sphdem.load_case("column-collapse")
    aspect = case.geometry.column_height / case.geometry.column_width
    ratios, heights = [], []
    for seed in SEEDS:
        summary, out = run_case("column-collapse", f"grains.seed={seed}", "time.end=0.7",
                                "output.vtk=false")
        final = summary["final"]
        # the deposit has stopped: its front (connected grains) moved less than d50 in the last
        # 0.1 s (a stray grain may still roll on the floor ahead of it: seed-dependent)
        series = read_series_columns(out / "series.csv")
        late = np.array(series["time"]) >= final["time"] - 0.1
        front = np.array(series["runout"])[late]
        assert front.max() - front.min() < case.grains.diameter, (seed, front)
        ratios.append(final["runout_ratio"])
        heights.append(final["final_height"])
    assert np.mean(ratios) == pytest.approx(lube_runout_ratio(aspect), rel=RUNOUT_TOLERANCE)
    # below a = 1.15 the top of the column stays in place (Lube et al. 2005): H_inf ~ H0
    assert np.mean(heights) == pytest.approx(case.geometry.column_height, rel=0.2)
