"""The Hertz-Mindlin contact (dem.contact = "hertz-mindlin"): its damping against a brute-force
impact, and a grain's impact on a wall against Hertz's contact time and the restitution."""
import math

import pytest

import sphdem
from sphdem.case.dem_schema import DemSection
from sphdem.case.schema import CaseError, load_case
from sphdem.dem.contact import CONTACT_LAWS
from sphdem.dem.hertz import effective_modulus, hertz_constant, hertz_damping_factor

#: the integral 2 int_0^1 (1 - x^(5/2))^(-1/2) dx of Hertz's contact time, t_c = this x
#: delta_max / v (Johnson 1985, Sec. 11.4)
HERTZ_TIME_FACTOR = 2.0 * 0.4 * math.gamma(0.4) * math.gamma(0.5) / math.gamma(0.9)


def scaled_impact(alpha, step=2e-4):
    """Brute force: x'' = -x^(3/2) - alpha x^(1/4) x', x(0) = 0, x'(0) = 1 (the impact in units
    delta* = (m* v^2/K)^(2/5), t* = delta*/v) by RK4 until x returns to 0: (e, duration)."""
    def accel(x, v):
        return 0.0 if x <= 0.0 else -x**1.5 - alpha * x**0.25 * v

    x, v, t = 0.0, 1.0, 0.0
    while True:
        k1 = (v, accel(x, v))
        k2 = (v + 0.5 * step * k1[1], accel(x + 0.5 * step * k1[0], v + 0.5 * step * k1[1]))
        k3 = (v + 0.5 * step * k2[1], accel(x + 0.5 * step * k2[0], v + 0.5 * step * k2[1]))
        k4 = (v + step * k3[1], accel(x + step * k3[0], v + step * k3[1]))
        x_new = x + step / 6.0 * (k1[0] + 2 * k2[0] + 2 * k3[0] + k4[0])
        v_new = v + step / 6.0 * (k1[1] + 2 * k2[1] + 2 * k3[1] + k4[1])
        if x_new <= 0.0 and t > 0.0:
            share = x / (x - x_new)
            return -(v + share * (v_new - v)), t + share * step
        x, v, t = x_new, v_new, t + step


@pytest.mark.parametrize("e", [0.1, 0.3, 0.5, 0.7, 0.9, 0.99])
def test_the_damping_gives_the_restitution_asked_for(e):
    """Tsuji's damping with alpha = sqrt(5) |ln e| / sqrt(ln^2 e + pi^2): the brute-force
    impact rebounds at e within 1e-5 (the velocity-independent restitution of that model)."""
    assert scaled_impact(hertz_damping_factor(e))[0] == pytest.approx(e, abs=1e-5)


def test_the_elastic_scaled_impact_lasts_hertz_time():
    """alpha = 0: the oracle itself against Hertz's analytic t_c (delta_max = (5/4)^(2/5))."""
    e, duration = scaled_impact(0.0)
    assert e == pytest.approx(1.0, abs=1e-6)
    assert duration == pytest.approx(HERTZ_TIME_FACTOR * 1.25**0.4, rel=1e-5)


@pytest.mark.parametrize("e", [0.3, 0.6, 0.9, 1.0])
def test_a_grain_hitting_a_wall_rebounds_at_e_after_hertz_contact_time(run_case, e):
    """grain-impact with dem.contact = hertz-mindlin: the rebound speed is e times the impact
    speed and the contact lasts Hertz's time (elastic, e = 1: 2.943 delta_max / v, with
    delta_max = (5 m v^2 / (4 K))^(2/5), K = 4/3 E* R^1/2 of the grain and the wall), or the
    brute-force impact's time for a damped contact, each within 2%."""
    speed = 0.5
    restitution = ["dem.normal_damping=0"] if e == 1.0 else [f"dem.restitution={e}"]
    settings = ["dem.contact=\"hertz-mindlin\"", "gravity.z=0", f"geometry.impact_speed={speed}",
                "geometry.drop_height=1e-5", "dem.dt_factor=0.01", "time.end=4e-4",
                "time.output_interval=1e-4"] + restitution
    summary, _ = run_case("grain-impact", *settings)
    final = summary["final"]
    case = load_case("grain-impact", settings)
    dem = case.dem
    r = 0.5 * case.grains.diameter
    m = case.grains.density * 4 / 3 * math.pi * r**3
    modulus = effective_modulus(dem.youngs_modulus, dem.poisson_ratio, dem.wall_youngs_modulus,
                                dem.wall_poisson_ratio)
    k = hertz_constant(modulus, r)
    scale = (m * speed**2 / k) ** 0.4  # delta*
    if e == 1.0:
        expected_time = HERTZ_TIME_FACTOR * (5.0 * m * speed**2 / (4.0 * k)) ** 0.4 / speed
    else:
        expected_time = scaled_impact(hertz_damping_factor(e))[1] * scale / speed
    assert final["grain_vz"] / speed == pytest.approx(e, rel=0.02)
    assert final["contact_time"] == pytest.approx(expected_time, rel=0.02)


def test_each_contact_law_is_offered_by_the_schema():
    import typing

    choices = typing.get_args(DemSection.model_fields["contact"].annotation)
    assert set(choices) == set(CONTACT_LAWS)


@pytest.mark.parametrize("override,key", [
    (["dem.poisson_ratio=0.5"], "poisson_ratio"),
    (["dem.youngs_modulus=0"], "youngs_modulus"),
    (["dem.normal_damping=0.01"], "normal_damping"),
    (["dem.dt=1e-4"], "Rayleigh"),
])
def test_hertz_mindlin_checks_its_own_coefficients(override, key):
    with pytest.raises(CaseError) as err:
        load_case("grain-impact", ["dem.contact=\"hertz-mindlin\""] + override)
    assert key in str(err.value)


def test_the_grain_step_of_hertz_mindlin_is_a_share_of_the_rayleigh_step():
    """dt = dt_factor x pi R sqrt(rho/G) / (0.1631 nu + 0.8766) (Li, Xu & Thornton 2005)."""
    case = sphdem.load_case("grain-impact", ["dem.contact=\"hertz-mindlin\"", "dem.dt_factor=0.1"])
    sim = sphdem.Simulation(case)
    dem, r = case.dem, 0.5 * case.grains.diameter
    shear = dem.youngs_modulus / (2 * (1 + dem.poisson_ratio))
    rayleigh = math.pi * r * math.sqrt(case.grains.density / shear) / (
        0.1631 * dem.poisson_ratio + 0.8766)
    assert sim.grains.dt == pytest.approx(0.1 * rayleigh, rel=1e-12)


def test_every_contact_law_has_its_passes():
    """The CPU loops are compiled per law (dem/drivers.GRAIN_PASSES says why): a law added to
    CONTACT_LAWS without its grain and wall passes fails here, not in a run."""
    from sphdem.dem.drivers import GRAIN_PASSES
    from sphdem.dem.wall_contacts import WALL_PASSES

    for law in CONTACT_LAWS.values():
        assert law in GRAIN_PASSES and law in WALL_PASSES
