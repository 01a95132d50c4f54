"""The laws of the Hertz-Mindlin contact (`dem.contact = "hertz-mindlin"`), one scalar function
each; contact.py composes them. The sand is given by its Young's modulus E and Poisson ratio nu
(the paper's Table 1: 100 MPa and 0.3; its walls 200 GPa and 0.25).

Notation as in laws.py; R* = R_i R_j / (R_i + R_j) (R* = R_i against a wall),
1/E* = (1 - nu_i^2)/E_i + (1 - nu_j^2)/E_j, 1/G* = (2 - nu_i)/G_i + (2 - nu_j)/G_j with
G = E / (2 (1 + nu)) (Johnson 1985, Contact Mechanics; LAMMPS GRANULAR's hertz/material and
mindlin sub-models)."""
import math

from numba import njit

from .laws import restitution_damping_factor

#: the Rayleigh step's denominator, 0.1631 nu + 0.8766 (Li, Xu & Thornton 2005)
RAYLEIGH_SLOPE = 0.1631
RAYLEIGH_OFFSET = 0.8766


def effective_modulus(youngs_i, poisson_i, youngs_j, poisson_j):
    """E* = 1 / ((1 - nu_i^2)/E_i + (1 - nu_j^2)/E_j) [Pa]."""
    return 1.0 / ((1.0 - poisson_i**2) / youngs_i + (1.0 - poisson_j**2) / youngs_j)


def shear_modulus(youngs, poisson):
    """G = E / (2 (1 + nu)) [Pa]."""
    return youngs / (2.0 * (1.0 + poisson))


def effective_shear_modulus(youngs_i, poisson_i, youngs_j, poisson_j):
    """G* = 1 / ((2 - nu_i)/G_i + (2 - nu_j)/G_j) [Pa] (Mindlin 1949)."""
    return 1.0 / ((2.0 - poisson_i) / shear_modulus(youngs_i, poisson_i)
                  + (2.0 - poisson_j) / shear_modulus(youngs_j, poisson_j))


@njit(cache=True, inline="always")
def hertz_constant(modulus_eff, radius_eff):
    """K = (4/3) E* sqrt(R*) of F = K delta^(3/2) [N/m^(3/2)]."""
    return 4.0 / 3.0 * modulus_eff * math.sqrt(radius_eff)


@njit(cache=True, inline="always")
def hertz_normal_force(modulus_eff, radius_eff, overlap):
    """The elastic Hertz force F = (4/3) E* sqrt(R*) delta^(3/2) (Hertz 1882)."""
    return hertz_constant(modulus_eff, radius_eff) * overlap * math.sqrt(overlap)


@njit(cache=True, inline="always")
def hertz_damping_coefficient(damping_factor, mass_eff, modulus_eff, radius_eff, overlap):
    """eta = alpha sqrt(m* K) delta^(1/4) [N s/m]: the viscoelastic damping of Tsuji, Tanaka &
    Ishida (1992), whose restitution does not depend on the impact speed; alpha comes from e
    through hertz_damping_factor."""
    return (damping_factor * math.sqrt(mass_eff * hertz_constant(modulus_eff, radius_eff))
            * math.sqrt(math.sqrt(overlap)))


@njit(cache=True, inline="always")
def mindlin_tangential_stiffness(shear_modulus_eff, radius_eff, overlap):
    """k_t = 8 G* sqrt(R* delta), the no-slip Mindlin (1949) stiffness [N/m]."""
    return 8.0 * shear_modulus_eff * math.sqrt(radius_eff * overlap)


@njit(cache=True, inline="always")
def hertz_elastic_energy(normal_force_elastic, overlap):
    """The work stored in a Hertz contact, (2/5) F delta [J]."""
    return 0.4 * normal_force_elastic * overlap


def rayleigh_time_step(radius, density, youngs, poisson):
    """dt_R = pi R sqrt(rho / G) / (0.1631 nu + 0.8766) (Li, Xu & Thornton 2005, Powder Tech.
    158): the time a Rayleigh wave crosses the grain, the usual bound on a Hertz DEM step."""
    return (math.pi * radius * math.sqrt(density / shear_modulus(youngs, poisson))
            / (RAYLEIGH_SLOPE * poisson + RAYLEIGH_OFFSET))


def hertz_damping_factor(restitution: float) -> float:
    """alpha of hertz_damping_coefficient for the restitution e: alpha = sqrt(5) |ln e| /
    sqrt(ln^2 e + pi^2), sqrt(5)/2 of the linear law's factor (laws.restitution_damping_factor).
    This is the damping
    2 sqrt(5/6) beta sqrt(S_n m*), S_n = 2 E* sqrt(R* delta), of Tsuji et al. (1992) as LIGGGHTS
    writes it. The scaled impact x'' = -x^(3/2) - alpha x^(1/4) x' integrated by brute force
    gives back e within 1e-5 for e from 0.1 to 0.99 (tests/unit/test_hertz_mindlin.py)."""
    return 0.5 * math.sqrt(5.0) * restitution_damping_factor(restitution)
