"""The channel references against each other: the bi-viscous closed form (Beverly & Tanner
1992) against the quadrature of the bounded regularised law, and its Bingham limit."""
import numpy as np
import pytest

from sphdem.analysis.references import (biviscous_channel_velocity, bingham_channel_velocity,
                                        papanastasiou_channel_velocity, relative_l2)

D, G, MU_P, TAU_Y = 0.01, 0.1, 5.0e-3, 5.0e-4
Z = np.linspace(-D, D, 401)


def test_the_bounded_quadrature_is_the_biviscous_closed_form_at_large_m():
    closed = biviscous_channel_velocity(Z, D, G, MU_P, TAU_Y, 10 * MU_P)
    quadrature = papanastasiou_channel_velocity(Z, D, G, MU_P, TAU_Y, 1000.0,
                                                max_viscosity=10 * MU_P)
    assert relative_l2(quadrature, closed) < 1e-5
    # the core creeps: u(0) = u(z_c) + G z_c^2 / (2 mu_max), z_c = tau_y mu_max/(mu_max - mu_p)/G
    zc = TAU_Y * 10 / 9 / G
    centre = ((G * (D**2 - zc**2) / 2 - TAU_Y * (D - zc)) / MU_P + G * zc**2 / (20 * MU_P))
    assert closed.max() == pytest.approx(centre, rel=1e-12)
    assert closed.max() > 1.1 * bingham_channel_velocity(0.0, D, G, MU_P, TAU_Y)


def test_the_biviscous_profile_tends_to_bingham():
    ideal = bingham_channel_velocity(Z, D, G, MU_P, TAU_Y)
    errors = [relative_l2(biviscous_channel_velocity(Z, D, G, MU_P, TAU_Y, k * MU_P), ideal)
              for k in (10, 100, 1000)]
    assert errors[0] > errors[1] > errors[2]
    assert errors[2] < 1e-3
