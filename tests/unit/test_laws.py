"""The scalar laws against their formulas."""
import math

import pytest

from sphdem.sph.eos import default_sound_speed, tait_density, tait_pressure, tait_stiffness
from sphdem.sph.rheology import (mixed_viscosity, mohr_coulomb_yield_stress, papanastasiou_viscosity,
                                 shear_rate_from_strain_rate)


def test_tait_round_trip_and_value():
    b = tait_stiffness(20.0, 1000.0, 7.0)
    assert b == pytest.approx(20.0**2 * 1000 / 7)
    assert tait_pressure(1010.0, 1000.0, b, 7.0, 0.0) == pytest.approx(b * (1.01**7 - 1))
    for p in (-500.0, 0.0, 1234.5, 1e5):
        rho = tait_density(p, 1000.0, b, 7.0, 25.0)
        assert tait_pressure(rho, 1000.0, b, 7.0, 25.0) == pytest.approx(p, rel=1e-12, abs=1e-9)


def test_sound_speed_rule():
    assert default_sound_speed(-9.81, 0.15) == pytest.approx(10 * math.sqrt(2 * 9.81 * 0.15))


def test_papanastasiou_limits():
    tau, mu0, m = 2.0, 1e-3, 500.0
    assert papanastasiou_viscosity(0.0, tau, mu0, m) == pytest.approx(m * tau + mu0)
    assert papanastasiou_viscosity(1e-12, tau, mu0, m) == pytest.approx(m * tau + mu0, rel=1e-8)
    g = 3.0
    assert papanastasiou_viscosity(g, tau, mu0, m) == pytest.approx(tau * (1 - math.exp(-m * g)) / g + mu0)
    assert papanastasiou_viscosity(5.0, 0.0, mu0, m) == mu0  # no yield stress: Newtonian


def test_mohr_coulomb_yield_stress():
    assert mohr_coulomb_yield_stress(0.0, 1000.0, 0.0, 0.6) == 0.0  # clear water
    assert mohr_coulomb_yield_stress(0.15, 1000.0, 10.0, 0.6) == pytest.approx(0.5 * (10 + 600))
    assert mohr_coulomb_yield_stress(0.5, -50.0, 10.0, 0.6) == pytest.approx(10.0)  # P < 0 -> 0


def test_mixed_viscosity_switch_at_0_3():
    mu = 2e-3
    a = 0.3
    assert mixed_viscosity(mu, a) == pytest.approx(mu * math.exp(2.5 * a / (1 - 39 * a / 64)))
    assert mixed_viscosity(mu, 0.3000001) == mu
    assert mixed_viscosity(mu, 0.0) == mu
    assert mixed_viscosity(mu, 0.1) == pytest.approx(mu * math.exp(0.25 / (1 - 3.9 / 64)))


def test_shear_rate_of_simple_shear():
    gdot = 4.0  # u = gdot * z: e_xz = gdot / 2
    assert shear_rate_from_strain_rate(0, 0, 0, 0, gdot / 2, 0) == pytest.approx(gdot)


def test_a_wall_pushes_the_averaged_water_and_never_pulls_it():
    """sph/laws.wall_pair_pressure: the density-product pair's P_i + P_w is P_i + P_w where
    that is not negative, and 0 where it would be (water in tension at a wall)."""
    from sphdem.sph.laws import wall_pair_pressure

    for p_i, p_w in [(300.0, 250.0), (-100.0, 250.0), (0.0, 0.0)]:
        assert p_i + wall_pair_pressure(p_i, p_w) == p_i + p_w
    for p_i, p_w in [(-252.0, 0.0), (-300.0, 100.0)]:
        assert p_i + wall_pair_pressure(p_i, p_w) == 0.0


def test_a_wall_pushes_the_paper_form_water_and_never_pulls_it():
    """sph/laws.wall_pair_pressure_squared: the paper-form pair's P_i/rho_i^2 + P_w/rho_w^2 is
    itself where not negative, and 0 where it would be (water in tension at a wall)."""
    from sphdem.sph.laws import wall_pair_pressure_squared

    def pair(p_i, rho_i, p_w, rho_w):
        return p_i / rho_i ** 2 + wall_pair_pressure_squared(p_i, rho_i, p_w, rho_w) / rho_w ** 2

    for p_i, rho_i, p_w, rho_w in [(300.0, 1001.0, 250.0, 1000.5), (-100.0, 999.8, 250.0, 1001.0),
                                   (0.0, 1000.0, 0.0, 1000.0)]:
        assert pair(p_i, rho_i, p_w, rho_w) == p_i / rho_i ** 2 + p_w / rho_w ** 2
    for p_i, rho_i, p_w, rho_w in [(-319.0, 998.9, 174.0, 1000.6), (-686.0, 997.7, 0.0, 1000.0)]:
        assert abs(pair(p_i, rho_i, p_w, rho_w)) < 1e-18


def _jump_exact(rest_density, stiffness_b, exponent, g_dot_r):
    """rho0 [(1 + rho0 g.r/B)^(1/lambda) - 1] in 40-digit decimal arithmetic (the oracle)."""
    from decimal import Decimal, getcontext
    getcontext().prec = 40
    base = 1 + Decimal(rest_density) * Decimal(g_dot_r) / Decimal(stiffness_b)
    return float(Decimal(rest_density) * (base ** (1 / Decimal(exponent)) - 1))


@pytest.mark.parametrize("exponent", [7.0, 1.0, 3.0])
def test_hydrostatic_jump_against_a_40_digit_oracle(exponent):
    """Fourtakas' rho^H_ji by its binomial series (|x| < 0.01) and by pow beyond: within 1e-13
    of the exact value relative to the jump, on either side of the switch and far from it. The
    pow form it replaces lost up to 6e-7 of the jump to cancellation at |x| = 1e-9."""
    from sphdem.sph.laws import hydrostatic_density_jump
    rho0, b = 1000.0, 1000.0 * 20.0**2 / 7.0
    for x in (1e-9, -3e-7, 2.5e-4, -2.5e-4, 2e-3, -5e-3, 0.0099, -0.0099, 0.0101, -0.02, 0.3):
        g_dot_r = x * b / rho0
        exact = _jump_exact(rho0, b, exponent, g_dot_r)
        error = abs(hydrostatic_density_jump(rho0, b, exponent, g_dot_r) - exact) / abs(exact)
        assert error < 1e-13, (x, error)
    g_dot_r = 1e-9 * b / rho0  # the negative control: pow(1 + x, a) - 1 at small x
    pow_form = rho0 * ((1.0 + rho0 * g_dot_r / b) ** (1.0 / exponent) - 1.0)
    exact = _jump_exact(rho0, b, exponent, g_dot_r)
    assert abs(pow_form - exact) / abs(exact) > 1e-8
