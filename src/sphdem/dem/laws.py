"""The DEM's physical laws, one scalar function each (Numba-compiled, reusable on the GPU).

Notation: overlap delta = R_i + R_j - |x_i - x_j| > 0 while two grains touch; m* = m_i m_j /
(m_i + m_j) (m* = m_i against a wall or a fixed grain); the normal n points from j to i.
"""
import math

from numba import njit


@njit(cache=True, inline="always")
def effective_mass(inverse_mass_i, inverse_mass_j):
    """m* = 1 / (1/m_i + 1/m_j); a fixed body has inverse mass 0."""
    return 1.0 / (inverse_mass_i + inverse_mass_j)


@njit(cache=True, inline="always")
def restitution_damping_factor(restitution):
    """beta(e) = -2 ln(e) / sqrt(pi^2 + ln(e)^2), so that gamma = beta sqrt(m* k) gives the
    linear spring-dashpot a coefficient of restitution e (docs/analytic.md, Grains)."""
    log_e = math.log(restitution)
    return -2.0 * log_e / math.sqrt(math.pi**2 + log_e**2)


@njit(cache=True, inline="always")
def dashpot_coefficient(damping_factor, mass_eff, stiffness):
    """gamma = beta sqrt(m* k) [N s/m]."""
    return damping_factor * math.sqrt(mass_eff * stiffness)


@njit(cache=True, inline="always")
def spring_dashpot_force(stiffness, dashpot, overlap, overlap_rate):
    """Normal contact force, paper Eq. 22: F^n = K^n delta + eta^n d(delta)/dt (repulsive > 0)."""
    return stiffness * overlap + dashpot * overlap_rate


@njit(cache=True, inline="always")
def coulomb_scale(tangential_force, normal_force, friction):
    """Factor that caps the tangential force at the Coulomb limit, paper Eq. 23:
    |F^s| <= mu |F^n|. Returns 1 while the contact sticks."""
    limit = friction * abs(normal_force)
    if tangential_force > limit and tangential_force > 0.0:
        return limit / tangential_force
    return 1.0


@njit(cache=True, inline="always")
def rolling_torque(rolling_friction, radius_eff, normal_force, spin, inertia, dt):
    """Magnitude of a constant-torque rolling resistance (Ai et al. 2011, model A):
    M_r = mu_r R* |F^n|, opposing the relative rolling, but never more than stops the relative
    spin |w_rel| within one step (I |w_rel| / dt), which removes the chatter at rest."""
    return min(rolling_friction * radius_eff * abs(normal_force), inertia * spin / dt)


@njit(cache=True, inline="always")
def critical_time_step(mass, stiffness):
    """The paper's critical DEM step, Eq. 35: dt_s = (2 pi / 5) sqrt(m / K^n)."""
    return 0.4 * math.pi * math.sqrt(mass / stiffness)


def contact_duration(mass_eff, stiffness, dashpot):
    """Analytic duration of a linear spring-dashpot contact: t_c = pi / sqrt(w0^2 - eta^2),
    w0^2 = k/m*, eta = gamma / (2 m*)."""
    omega0_sq = stiffness / mass_eff
    eta = dashpot / (2.0 * mass_eff)
    return math.pi / math.sqrt(omega0_sq - eta**2)


def analytic_restitution(mass_eff, stiffness, dashpot):
    """e = exp(-eta t_c) of the linear spring-dashpot."""
    return math.exp(-dashpot / (2.0 * mass_eff) * contact_duration(mass_eff, stiffness, dashpot))


@njit(cache=True, inline="always")
def bond_breaks(normal_tension, shear_force, normal_strength, shear_strength):
    """A bond fails for good when its tension or its shear force exceeds its strength."""
    return normal_tension > normal_strength or shear_force > shear_strength
