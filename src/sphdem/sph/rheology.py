"""Rheology of the water-sediment mixture (paper Eqs. 8, 14, 15, 16; docs/paper_model.md section 2)."""
import math

from numba import njit

#: sediment fraction above which Eq. 16 stops amplifying the viscosity (the paper's switch)
MIXTURE_FRACTION_LIMIT = 0.3


@njit(cache=True)
def papanastasiou_viscosity(shear_rate, yield_stress, plastic_viscosity, regularisation):
    """Regularised Bingham viscosity, Eq. 15 (Papanastasiou 1987):
    mu_eff = tau_y (1 - exp(-m |g|)) / |g| + mu0.

    At |g| -> 0 the limit m tau_y + mu0 is taken without dividing by zero: for m|g| < 1e-8 the
    series (1 - exp(-x))/x = 1 - x/2 is used.
    """
    x = regularisation * shear_rate
    if x < 1e-8:
        return plastic_viscosity + yield_stress * regularisation * (1.0 - 0.5 * x)
    return plastic_viscosity + yield_stress * (1.0 - math.exp(-x)) / shear_rate


@njit(cache=True)
def mohr_coulomb_yield_stress(sediment_fraction, pressure, cohesion, friction_coefficient):
    """Yield stress of the mixture (docs/paper_model.md 2):
    tau_y = min(1, alpha_s / 0.3) (c + max(P, 0) tan(phi)), tan(phi) = the grains' friction.
    Clear water (alpha_s = 0) has no yield stress and is Newtonian.
    """
    share = sediment_fraction / MIXTURE_FRACTION_LIMIT
    if share > 1.0:
        share = 1.0
    return share * (cohesion + max(pressure, 0.0) * friction_coefficient)


@njit(cache=True)
def mixed_viscosity(effective_viscosity, sediment_fraction):
    """Mixed viscosity, Eq. 16 (a Vand-type law):
    mu_mix = mu_eff exp(2.5 a / (1 - 39 a / 64)) for a = alpha_s <= 0.3, mu_eff above."""
    a = sediment_fraction
    if a <= 0.0 or a > MIXTURE_FRACTION_LIMIT:
        return effective_viscosity
    return effective_viscosity * math.exp(2.5 * a / (1.0 - 39.0 * a / 64.0))


@njit(cache=True)
def bounded_viscosity(viscosity, max_viscosity):
    """mu = min(mu_mix, mu_max): a bi-viscous bound on Eqs. 15-16 (the bi-viscosity model of
    Beverly & Tanner 1992, J. Non-Newtonian Fluid Mech. 42): below the shear rate
    tau_y / mu_max the fluid creeps at mu_max instead of standing as a plug. It keeps the
    viscous step 0.125 h^2 rho / mu_max (docs/model.md); mu_max <= 0 means no bound."""
    if max_viscosity > 0.0 and viscosity > max_viscosity:
        return max_viscosity
    return viscosity


@njit(cache=True)
def shear_rate_from_strain_rate(exx, eyy, ezz, exy, exz, eyz):
    """|g| = sqrt(2 e:e) of the symmetric strain-rate tensor (Eq. 14)."""
    return math.sqrt(2.0 * (exx * exx + eyy * eyy + ezz * ezz
                            + 2.0 * (exy * exy + exz * exz + eyz * eyz)))
