"""Verification of the fluid-grain coupling (issue 4): each test asserts a number against an
analytic solution or a conservation law."""
import functools
import math

import numpy as np
import pytest

from sphdem.case.schema import load_case
from sphdem.simulation import Simulation
from sphdem.state import FIXED_GRAIN, FLUID, FREE_GRAIN

GRAVITY = 9.81
WATER = 1000.0


def schiller_naumann_terminal_velocity(d, mu, rho_s, rho_f=WATER, g=GRAVITY):
    """Solve (rho_s - rho_f) g pi d^3/6 = 1/2 rho_f Cd(Re) pi d^2/4 u^2 by bisection, with
    Cd = 24/Re (1 + 0.15 Re^0.687) (Re <= 1000) or 0.42 (docs/analytic.md)."""
    def excess(u):
        re = rho_f * u * d / mu
        cd = 24.0 / re * (1.0 + 0.15 * re**0.687) if re <= 1000.0 else 0.42
        return (rho_s - rho_f) * g * d / 6.0 - 0.5 * rho_f * cd * u * u / 4.0
    lo, hi = 1e-12, 100.0
    for _ in range(200):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if excess(mid) > 0 else (lo, mid)
    return 0.5 * (lo + hi)


def settling_case(dim, d, mu, dx, width, end, density=2650.0, h_factor=1.3, fall=0.0,
                  drag="gidaspow", model="paper"):
    """A tank `width` wide (rounded to whole particle spacings, so the water is symmetric), deep
    enough for the grain to fall `fall` and stay 6 h above the floor and 4 h under the surface."""
    width = round(width / dx) * dx
    h = h_factor * dx
    release = max(1.35 * width, fall + 6.0 * h)
    return load_case({
        "case": {"dim": dim},
        "geometry": {"kind": "settling-grain", "tank_width": width, "tank_depth": width,
                     "water_height": max(1.6 * width, release + 4.0 * h),
                     "release_height": release},
        "grains": {"diameter": d, "density": density}, "fluid": {"viscosity": mu},
        "sph": {"dx": dx, "h_factor": h_factor, "viscous_operator": "morris"},
        "coupling": {"drag": drag, "model": model}, "time": {"end": end}})


def run_until(sim, end):
    while sim.time < end:
        sim.advance()


# (d, mu): particle Reynolds numbers near 0.5, 10 and 100 at terminal velocity
SETTLING = {"Re0.5": (0.1e-3, 1.3e-3), "Re10": (0.4e-3, 2.0e-3), "Re100": (0.85e-3, 1.0e-3)}
#: fluid spacing in grain diameters, (2D, 3D): h/d = 1.3 x this. At low Re the grain's own
#: disturbance of the water in its support decays slowly (as d/h), so the support is wider
SPACING = {"Re0.5": (5.0, 5.0), "Re10": (3.0, 3.0), "Re100": (3.0, 2.0)}


def _settle(dim, label, drag="gidaspow", u_t=None, model="paper"):
    """Release the grain, wait until it has settled (6 relaxation times for linear drag, which
    approaches u_t as 1 - exp(-t/tau); 4 for quadratic drag, as tanh(t/tau)), then average its
    slip and speed over the next 4 (2) relaxation times: the pressure noise of the weakly
    compressible water shakes a grain this light by about +/-2% from step to step."""
    d, mu = SETTLING[label]
    if u_t is None:
        u_t = schiller_naumann_terminal_velocity(d, mu, 2650.0)
    relax = u_t / (GRAVITY * 1650.0 / 2650.0)  # the time to reach u_t at the initial acceleration
    settle, window = (6.0, 4.0) if WATER * u_t * d / mu < 50 else (4.0, 2.0)
    spacing = SPACING[label][dim - 2] * d
    width = max(30 * d, 12 * spacing) if dim == 2 else 10 * spacing
    end = (settle + window) * relax
    sim = Simulation(settling_case(dim, d, mu, spacing, width, 1.0, fall=u_t * end,
                                   drag=drag, model=model))
    run_until(sim, settle * relax)
    g = sim.grains.grains
    slips, speeds = [], []
    while sim.time < end:
        sim.advance()
        slips.append(sim.coupling.per_grain("u_bar")[0, 2] - g.vel[0, 2])
        speeds.append(-g.vel[0, 2])
    return sim, u_t, float(np.mean(slips)), float(np.mean(speeds)), WATER * u_t * d / mu


#: the lone grain's 2D runs in CI: Re 100 (the shortest); Re 0.5 and 10 (32 and 40 s in a
#: cold CI cache, session 15) run with pytest -m long
SETTLING_IN_CI = [label if label == "Re100" else pytest.param(label, marks=pytest.mark.long)
                  for label in SETTLING]


@pytest.mark.parametrize("label", SETTLING_IN_CI)
def test_terminal_velocity_2d(label):
    """A grain's settling velocity relative to the water around it (its slip) reaches the
    Schiller-Naumann terminal velocity within 3% (2D). The velocity against the far water is
    not asserted in 2D: a 2D grain stands for a row of grains one slab apart, which drags the
    water along (docs/validation.md)."""
    sim, u_t, slip, speed, reynolds = _settle(2, label)
    assert slip == pytest.approx(u_t, rel=0.03), (label, reynolds, slip, u_t, speed)


@pytest.mark.parametrize("drag", ["di-felice", pytest.param("beetstra", marks=pytest.mark.long)])
def test_each_drag_closure_settles_a_lone_grain_at_its_own_terminal_velocity(drag):
    """The seam: with coupling.drag = di-felice or beetstra the force loop runs that closure.
    A lone grain (eps = 1) at Re about 10 reaches the slip where the closure's drag carries its
    submerged weight, (rho_s - rho_f) g = zeta(1, u) u, within 3% (2D). The closures' lone-grain
    speeds differ from Schiller-Naumann's by more than that (Di Felice -7.9%, Beetstra +5.1%
    here), so running Gidaspow's law instead fails the test."""
    from sphdem.analysis.references import _bisect
    from sphdem.coupling.drag import drag_law

    d, mu = SETTLING["Re10"]
    law = drag_law(drag)
    u_t = _bisect(lambda u: GRAVITY * 1650.0 - law(1.0, u, d, WATER, mu) * u, 0.0, 10.0)
    gidaspow_u_t = schiller_naumann_terminal_velocity(d, mu, 2650.0)
    sim, _, slip, speed, reynolds = _settle(2, "Re10", drag=drag, u_t=u_t)
    assert slip == pytest.approx(u_t, rel=0.03), (drag, reynolds, slip, u_t, gidaspow_u_t)
    assert abs(slip / gidaspow_u_t - 1.0) > 0.03, (drag, slip, gidaspow_u_t)


@pytest.mark.long  # 1.2, 3.2 and over 6 min in a cold CI cache (session 15)
@pytest.mark.parametrize("label", list(SETTLING))
def test_terminal_velocity_3d(label):
    """3D: the slip reaches u_t within 3%; at Re 10 and 100 so does the velocity against the
    far water. At Re 0.5 (u_t = 6 mm/s) the tank's own residual currents are a sizeable share
    of u_t, so the velocity against the far water is reported, not asserted
    (docs/validation.md)."""
    sim, u_t, slip, speed, reynolds = _settle(3, label)
    assert slip == pytest.approx(u_t, rel=0.03), (label, reynolds, slip, u_t, speed)
    if reynolds > 1.0:
        assert speed == pytest.approx(u_t, rel=0.03), (label, reynolds, slip, u_t, speed)


@pytest.mark.parametrize("dim", [2, pytest.param(3, marks=pytest.mark.long)])  # 3D: 1.9 min
def test_buoyancy_on_a_fixed_grain_is_archimedes(dim):
    """The fluid force on a fixed grain at depth in still water is rho g V within 2%, averaged
    over the slow pressure oscillation of the small tank (about +/-4% in 3D)."""
    d = 0.85e-3
    case = settling_case(dim, d, 1e-3, 2.5 * d, (30 if dim == 2 else 20) * d, 1.0)
    sim = Simulation(case)
    g = sim.grains.grains
    g.kind[0] = FIXED_GRAIN
    run_until(sim, 0.01)  # past the first start-up pressure wave
    forces = []
    while sim.time < 0.1:
        sim.advance()
        forces.append(sim.coupling.force[0, 2])
    expected = WATER * GRAVITY * math.pi * d**3 / 6.0
    assert np.mean(forces) == pytest.approx(expected, rel=0.02)


@pytest.mark.long  # 5.3 and 5.4 min in a cold CI cache (session 15)
@pytest.mark.parametrize("model", ["paper", "averaged"])
def test_neutrally_buoyant_grain_stays_put(model):
    """A grain as dense as the water, released in still water, drifts less than 0.05 d in 1 s
    (2D). The water is made still first: the grain is held while the start-up waves of the
    tank die out (0.3 s), with the artificial viscosity alpha = 0.02 of DualSPHysics' cases and
    h = 1.2 dx, which keep the still water's own particles within 0.1 d over the second. It
    needs both the displaced water taken off the water's weight (without it the water around
    the grain carries the grain too and lifts it 2.8 mm) and the water's own pressure
    acceleration for the buoyancy in a full support (the fit's 1.5% steeper gradient lifts it
    3.2 mm): docs/model.md. The averaged model (issue 18's bar 6) needs neither: its water
    is not inside the grain."""
    d = 0.85e-3
    case = settling_case(2, d, 1e-3, 2.55e-3, 0.025, 1.0, density=WATER, h_factor=1.2,
                         model=model)
    case.sph.artificial_viscosity = 0.02
    sim = Simulation(case)
    g = sim.grains.grains
    g.kind[0] = FIXED_GRAIN
    run_until(sim, 0.3)
    g.kind[0] = FREE_GRAIN
    start = g.pos[0].copy()
    run_until(sim, 1.3)
    drift = float(np.linalg.norm(g.pos[0] - start))
    assert drift < 0.05 * d, drift


def periodic_suspension(dim):
    return load_case({
        "case": {"dim": dim}, "gravity": {"z": 0.0},
        "geometry": {"kind": "hindered-settling", "box_width": 0.006, "box_depth": 0.006,
                     "box_height": 0.006, "volume_fraction": 0.1, "suspension_height": 1.0,
                     "walls": False},
        "grains": {"diameter": 0.3e-3}, "fluid": {"sound_speed": 4.0},
        "sph": {"dx": 0.5e-3, "viscous_operator": "morris"}, "time": {"end": 1.0}})


@pytest.mark.parametrize("dim", [2, pytest.param(3, marks=pytest.mark.long)])  # 3D: 1.6 min
def test_momentum_is_conserved_with_the_sub_steps(dim):
    """Gravity off, no wall anywhere (periodic box): fluid plus grains keep their momentum to
    1e-10 of its scale over 1,000 fluid steps, grain sub-steps and contacts included."""
    sim = Simulation(periodic_suspension(dim))
    rng = np.random.default_rng(7)
    p = sim.particles
    g = sim.grains.grains
    axes = [0, 2] if dim == 2 else [0, 1, 2]
    for a in axes:
        p.vel[p.kind == FLUID, a] = rng.uniform(-0.02, 0.02, int((p.kind == FLUID).sum()))
        g.vel[:, a] = rng.uniform(-0.05, 0.05, len(g))
    start = sim.coupling.total_momentum()
    scale = float(np.abs(g.mass[:, None] * g.vel).sum() + np.abs(
        p.mass[:, None] * p.vel).sum() / sim.coupling.fluid_side_scale)
    substeps = 0
    contacts = 0
    for _ in range(1000):
        sim.advance()
        substeps += sim.coupling.substeps
        contacts += int(sim.grains.contact_count.sum())
    assert substeps > 1000  # the grains did take sub-steps
    assert contacts > 0  # ... and collided
    change = np.abs(sim.coupling.total_momentum() - start).max()
    assert change < 1e-10 * scale, (change, scale)


def suspension_case(phi, dim=2, model="paper", dx=1.2e-3, width=0.012):
    """The closed box of the hindered-settling tests (benchmarks/rz_spacing.py varies dx and the
    periodic width)."""
    return load_case({
        "case": {"dim": dim},
        "geometry": {"kind": "hindered-settling", "box_width": width, "box_depth": width,
                     "box_height": 0.024, "volume_fraction": phi, "suspension_height": 0.9},
        "grains": {"diameter": 0.3e-3},
        "sph": {"dx": dx, "h_factor": 1.2, "viscous_operator": "morris"},
        "coupling": {"model": model}, "time": {"end": 1.0}})


def closure_slip(porosity, buoyancy_density, viscosity, d, rho_s, rho_f=WATER, g=GRAVITY):
    """The slip s of the closure's own steady force balance per unit grain volume,
    zeta(eps, s; mu_mix) s = g (rho_s - rho_b), with rho_b g the buoyancy per unit volume that
    the mixture's pressure gradient gives; by bisection."""
    from sphdem.coupling.laws import gidaspow_exchange

    target = g * (rho_s - buoyancy_density)
    lo, hi = 0.0, 10.0
    for _ in range(200):
        mid = 0.5 * (lo + hi)
        if gidaspow_exchange(porosity, mid, d, rho_f, viscosity) * mid < target:
            lo = mid
        else:
            hi = mid
    return 0.5 * (lo + hi)


@functools.lru_cache(maxsize=None)  # one run per phi serves the closure and the external law
def measure_suspension(phi, start=0.01, end=0.04, model="paper"):
    """Time averages over the grains that are free (no contact) and above the floor layer:
    slip, porosity, mixed viscosity at the grains and the buoyancy density F_b / (V g), the
    mixture's pressure gradient as the grains feel it."""
    sim = Simulation(suspension_case(phi, model=model))
    g = sim.grains.grains
    c = sim.coupling
    run_until(sim, start)
    samples = []
    while sim.time < end:
        sim.advance()
        free = (sim.grains.contact_count == 0) & (g.pos[:, 2] > 0.1 * 0.024)
        buoyancy = c.buoyancy[free, 2] / (g.volume[free] * GRAVITY)  # what the grains get
        u_bar, mu_bar = c.per_grain("u_bar"), c.per_grain("mu_bar")
        samples.append(((u_bar[free, 2] - g.vel[free, 2]).mean(), c.porosity[free].mean(),
                        mu_bar[free].mean(), buoyancy.mean(), (-g.vel[free, 2]).mean()))
    slip, eps, mu, rho_b, speed = np.mean(samples, axis=0)
    return dict(slip=slip, porosity=eps, viscosity=mu, buoyancy_density=rho_b, speed=speed)


@pytest.mark.long  # 1.1, 0.8 and 1.0 min in a cold CI cache (session 15)
@pytest.mark.parametrize("phi", [0.05, 0.15, 0.3])
def test_hindered_settling_meets_the_closure_balance(phi):
    """The mean slip of a settling suspension (2D, closed box) equals the steady slip of the
    closure's own force balance within 5%: Gidaspow drag at the measured porosity and mixed
    viscosity against the weight less the buoyancy of the measured mixture pressure gradient.
    Wen-Yu at phi = 0.05 and 0.15, Ergun at 0.3. That gradient is the mixture's weight within
    2% (measured +0.4, +0.9, +1.3%; without the displaced weight +4.6 to +20%)."""
    m = measure_suspension(phi)
    predicted = closure_slip(m["porosity"], m["buoyancy_density"], m["viscosity"], 0.3e-3, 2650.0)
    assert (m["porosity"] < 0.78) == (phi == 0.3)  # the branch the case is meant to test
    assert m["slip"] == pytest.approx(predicted, rel=0.05), (m, predicted)
    # the pressure gradient the grains feel carries the mixture's weight, rho_f + phi
    # (rho_s - rho_f): the displaced water is not counted twice (docs/model.md)
    mixture = WATER + (1.0 - m["porosity"]) * (2650.0 - WATER)
    assert m["buoyancy_density"] == pytest.approx(mixture, rel=0.02), (m, mixture)


@pytest.mark.long  # the same runs as the closure balance's
@pytest.mark.parametrize("phi", [0.05, 0.15, pytest.param(0.3, marks=pytest.mark.xfail(
    strict=True, reason="Gidaspow's Ergun branch settles the phi = 0.3 suspension 33% slower "
    "than Richardson-Zaki (measured -32.7%); issue 18's bar 3"))])
def test_hindered_settling_speed_against_richardson_zaki(phi):
    """The external law: the grains' mean settling speed in the closed box (the zero-volume-flux
    frame) is Richardson & Zaki's u_t (1 - phi)^n within 10%, u_t of Schiller-Naumann and n from
    its Re (4.4 Re^-0.1 at Re_t = 13). Measured: -2.5% at phi = 0.05, -4.7% at 0.15."""
    from sphdem.analysis.references import richardson_zaki_exponent

    d, mu = 0.3e-3, 1e-3
    u_t = schiller_naumann_terminal_velocity(d, mu, 2650.0)
    n = richardson_zaki_exponent(WATER * u_t * d / mu)
    m = measure_suspension(phi)
    assert m["speed"] == pytest.approx(u_t * (1.0 - phi) ** n, rel=0.10), (m, u_t, n)


@pytest.mark.long  # over 5 min in a cold CI cache (session 15)
def test_still_water_over_a_bed_for_one_second(tmp_path):
    """The built-in still-water bed (2D), 1 s: fluid speed below 0.01 sqrt(g H), no grain moved
    by 0.1 d50, bed pressure within 5% of rho g H, no fluid particle sinks below the bed
    surface by more than a quarter spacing (the bed boundary holds the water above it), and the
    bed is not counted as suspended: max alpha_s below 1e-3 (issue 19; with
    coupling.mobilisation = 'sliding' it reads up to 0.039, grains flickering on the Coulomb
    limit).
    The speed is checked after the tank's start-up wave (0.1 s): a plain tank without grains
    shows the same 0.0125 m/s at its free-surface corner at t = 0.03 s (docs/validation.md)."""
    import csv

    from sphdem.runner import run_case

    case = load_case("still-water-bed", ["output.vtk=false", "output.progress=false",
                                          "geometry.tank_width=0.04", "geometry.water_depth=0.04"])
    run_case(case, tmp_path / "run")
    rows = list(csv.DictReader(open(tmp_path / "run" / "series.csv")))
    assert float(rows[-1]["time"]) >= 1.0
    depth = case.geometry.water_depth
    rho_gh = WATER * GRAVITY * depth
    later = rows[1:]  # the first row is written before the first step
    settled = [r for r in later if float(r["time"]) >= 0.1]
    assert max(float(r["u_max"]) for r in settled) < 0.01 * math.sqrt(GRAVITY * depth)
    assert max(float(r["grain_disp_max"]) for r in later) < 0.1 * case.grains.diameter
    for r in later:
        assert float(r["p_bed"]) == pytest.approx(rho_gh, rel=0.05)
    assert max(float(r["fluid_depth_into_bed"]) for r in later) < 0.25 * case.sph.dx
    assert max(float(r["max_sediment_fraction"]) for r in rows) < 1e-3


@pytest.mark.long
def test_water_released_onto_a_bed_runs_over_it_and_erodes_it(tmp_path):
    """docs/paper_model.md 4.5, second half: a 4 cm column released over the bed runs across it (its front
    moves faster than a quarter of the Ritter speed 2 sqrt(g H) on this rough, no-slip bed)
    instead of draining into it, and it erodes the bed (grains displaced by more than d50,
    mobilised grains, a suspended fraction in the water)."""
    from sphdem.io.series import read_series_columns
    from sphdem.runner import run_case

    case = load_case("still-water-bed", [
        "output.vtk=false", "output.progress=false", "geometry.tank_width=0.06",
        "geometry.bed_height=0.01", "geometry.water_depth=0.04", "geometry.water_length=0.02",
        "time.end=0.08", "time.output_interval=0.02"])
    run_case(case, tmp_path / "run")
    s = read_series_columns(tmp_path / "run" / "series.csv")
    g = case.geometry
    advance = s["front_x"][-1] - g.water_length
    assert advance > 0.5 * math.sqrt(GRAVITY * g.water_depth) * s["time"][-1], advance
    assert s["grains_moved"][-1] > 10
    assert max(s["mobilised_grains"]) > 10 and max(s["max_sediment_fraction"]) > 0.01


@pytest.mark.parametrize("label", SETTLING_IN_CI)
def test_terminal_velocity_2d_averaged_model(label):
    """coupling.model = 'averaged': the lone grain (its water's eps at the grain, 0.992-0.997,
    includes its own volume smoothed over the support) reaches the Schiller-Naumann slip within
    3% (2D; measured -2.3% at Re 8.7, -0.95% at Re 0.49, -2.1% at Re 113), and above Re 1 its
    own speed too (-0.74%, -2.1%). At Re 0.5 the 2D grain's own speed is +4.3%: the slab's row
    of grains drags the water along (see test_terminal_velocity_2d)."""
    sim, u_t, slip, speed, reynolds = _settle(2, label, model="averaged")
    assert slip == pytest.approx(u_t, rel=0.03), (label, reynolds, slip, u_t, speed)
    if reynolds > 1.0:
        assert speed == pytest.approx(u_t, rel=0.03), (label, reynolds, slip, u_t, speed)


def averaged_suspension_speed(phi, dx=1.2e-3, width=0.012):
    """measure_suspension's mean settling speed with the averaged model and Di Felice's drag
    (the water's viscosity in it, coupling.drag_viscosity = 'auto')."""
    case = suspension_case(phi, model="averaged", dx=dx, width=width)
    case.coupling.drag = "di-felice"
    sim = Simulation(case)
    g = sim.grains.grains
    run_until(sim, 0.01)
    speeds = []
    while sim.time < 0.04:
        sim.advance()
        free = (sim.grains.contact_count == 0) & (g.pos[:, 2] > 0.1 * 0.024)
        speeds.append((-g.vel[free, 2]).mean())
    return float(np.mean(speeds))


@pytest.mark.slow
@pytest.mark.parametrize("phi", [0.1, pytest.param(0.2, marks=[pytest.mark.long, pytest.mark.xfail(
    strict=True, reason="measured -10.9% against Richardson-Zaki (issue 18's bar 3)")]),
    pytest.param(0.3, marks=[pytest.mark.long, pytest.mark.xfail(
        strict=True, reason="measured -17.7% against Richardson-Zaki (issue 18's bar 3)")])])
def test_averaged_sedimentation_against_richardson_zaki(phi):
    """Issue 18's bar 3, the external law: with the averaged model and Di Felice's drag the
    suspension's mean settling speed in the closed box (zero volume flux: the water displaced
    flows up) is u_t (1 - phi)^n within 10% (n from Re_t, as above). Measured -8.3%, -10.9%,
    -17.7% at phi = 0.1, 0.2, 0.3 (session 27; -8.2%, -10.5%, -17.4% in session 11); the
    closure's own balance in that frame gives -5.8%, -5.6%, -8.4% (docs/validation.md)."""
    from sphdem.analysis.references import richardson_zaki_exponent

    d, mu = 0.3e-3, 1e-3
    u_t = schiller_naumann_terminal_velocity(d, mu, 2650.0)
    n = richardson_zaki_exponent(WATER * u_t * d / mu)
    assert averaged_suspension_speed(phi) == pytest.approx(u_t * (1.0 - phi) ** n, rel=0.10)
