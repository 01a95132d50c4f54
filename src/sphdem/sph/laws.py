"""Pair laws of the fluid: one term of Eqs. 4-5 each, as scalar functions of one pair.

Conventions: r = x_i - x_j (minimum image), F = (1/r) dW/dr (see kernels.py), so that
grad_i W_ij = F r. V_j = m_j / rho_j is the neighbour's volume.
"""
from numba import njit

from ..state import FLUID


@njit(cache=True, inline="always")
def continuity_term(mass_j, vdotr, grad_factor):
    """Eq. 4: d rho_i/dt += m_j (v_i - v_j) . grad_i W_ij."""
    return mass_j * vdotr * grad_factor


@njit(cache=True, inline="always")
def density_diffusion_term(delta, h, sound_speed, rho_i, rho_j, hydrostatic_jump, volume_j,
                           grad_factor):
    """delta-SPH density diffusion (Molteni & Colagrossi 2009; Fourtakas et al. 2019):
    d rho_i/dt += 2 delta h c0 V_j [(rho_j - rho_i) - rho^H_ji] (r_ji . grad_i W)/|r|^2,
    with (r_ji . grad_i W)/|r|^2 = -F. rho^H_ji is the hydrostatic density difference (zero for the
    plain Molteni-Colagrossi form), so that a fluid at rest under gravity is not diffused."""
    return -2.0 * delta * h * sound_speed * ((rho_j - rho_i) - hydrostatic_jump) * volume_j \
        * grad_factor


#: |x| below which (1 + x)^a - 1 is summed as its binomial series to the x^6 term (for
#: 0 < a <= 1): the terms left out, below |binom(a, 7)| |x|^7 / (1 - |x|), are then under 1e-13
#: of the result, where pow(1 + x, a) - 1 loses up to 6e-7 of it to cancellation at |x| = 1e-9
#: (tests/unit/test_laws.py); and the series is cheaper than a pow (docs/performance.md)
HYDROSTATIC_SERIES_LIMIT = 0.01


@njit(cache=True, inline="always")
def power_minus_one(x, a):
    """(1 + x)^a - 1 for x > -1: the binomial series sum_{n=1..6} binom(a, n) x^n where
    |x| < HYDROSTATIC_SERIES_LIMIT and 0 < a <= 1 (no cancellation against the 1), else
    pow(1 + x, a) - 1. The coefficients depend on a alone, so that the compiler may hoist them
    out of a loop over pairs."""
    if a > 1.0 or abs(x) >= HYDROSTATIC_SERIES_LIMIT:
        return (1.0 + x) ** a - 1.0
    c1 = a
    c2 = c1 * (a - 1.0) / 2.0
    c3 = c2 * (a - 2.0) / 3.0
    c4 = c3 * (a - 3.0) / 4.0
    c5 = c4 * (a - 4.0) / 5.0
    c6 = c5 * (a - 5.0) / 6.0
    return x * (c1 + x * (c2 + x * (c3 + x * (c4 + x * (c5 + x * c6)))))


@njit(cache=True, inline="always")
def hydrostatic_density_jump(rest_density, stiffness_b, exponent, g_dot_rji):
    """rho^H_j - rho^H_i = rho0 [(1 + rho0 g.(x_j - x_i)/B)^(1/lambda) - 1] (Fourtakas 2019),
    from the Tait law (Eq. 18) inverted for the hydrostatic pressure difference; the base is
    floored at 1e-6 (a pair more than B/(rho0 g) apart vertically, never within 2h)."""
    x = rest_density * g_dot_rji / stiffness_b
    if x < 1e-6 - 1.0:
        x = 1e-6 - 1.0
    return rest_density * power_minus_one(x, 1.0 / exponent)


@njit(cache=True, inline="always")
def pressure_term(mass_j, p_i, rho_i, p_j, rho_j, grad_factor):
    """Eq. 5 (isotropic part of sigma, Eq. 7): dv_i/dt += -m_j (P_i/rho_i^2 + P_j/rho_j^2) grad W;
    returns the scalar that multiplies r."""
    return -mass_j * (p_i / (rho_i * rho_i) + p_j / (rho_j * rho_j)) * grad_factor


@njit(cache=True, inline="always")
def pressure_term_density_product(mass_j, p_i, rho_i, p_j, rho_j, grad_factor):
    """Eq. 5's pressure term in the form -m_j (P_i + P_j)/(rho_i rho_j) grad W (Monaghan 2005,
    Rep. Prog. Phys. 68, Eq. 3.14's family; symmetric in i, j, so momentum is exact):
    -(1/rho_i) sum_j V_j (P_i + P_j) grad W = -(grad P)/rho_i where the volumes V_j tile
    space, whatever the gradient of rho. The averaged fluid's rho = eps rho jumps from 0.4 rho to
    rho over h at a bed's top, where the paper's form leaves a residue of two large
    cancelling terms (docs/model.md). Returns the scalar that multiplies r."""
    return -mass_j * (p_i + p_j) / (rho_i * rho_j) * grad_factor


@njit(cache=True, inline="always")
def wall_pair_pressure(p_i, p_w):
    """The wall's pressure in the density-product pair with fluid particle i: P_w, or -P_i where
    P_i + P_w < 0, so that the pair's P_i + P_w is never below zero: a wall pushes the water and
    never pulls it (no tension at a wall, as the floor of P_w at the background pressure is
    meant to give; with P_i < 0, P_w = 0 alone still pulls). Docs/model.md."""
    if p_i + p_w < 0.0:
        return -p_i
    return p_w


@njit(cache=True, inline="always")
def wall_pair_pressure_squared(p_i, rho_i, p_w, rho_w):
    """The wall's pressure in the paper's pair form (pressure_term) with fluid particle i: P_w,
    or -P_i rho_w^2 / rho_i^2 where P_i/rho_i^2 + P_w/rho_w^2 < 0, so that the pair's term is
    never below zero and a wall never pulls the water, as wall_pair_pressure in the
    density-product form. Without it, water at P_i < 0 beside the 3D wall jet's side walls was
    pulled onto them (docs/model.md, "The pressure term's form")."""
    if p_i / (rho_i * rho_i) + p_w / (rho_w * rho_w) < 0.0:
        return -p_i * (rho_w * rho_w) / (rho_i * rho_i)
    return p_w


@njit(cache=True, inline="always")
def artificial_viscosity_term(mass_j, alpha, h, sound_speed, rho_i, rho_j, vdotr, r2, grad_factor):
    """Monaghan (1992) artificial viscosity: dv_i/dt += -m_j Pi_ij grad W with
    Pi_ij = -alpha c0 mu_ij / rho_ij, mu_ij = h v_ij.r_ij / (r^2 + 0.01 h^2), only for
    approaching pairs (v_ij.r_ij < 0). Returns the scalar that multiplies r."""
    if vdotr >= 0.0:
        return 0.0
    mu_ij = h * vdotr / (r2 + 0.01 * h * h)
    pi_ij = -alpha * sound_speed * mu_ij / (0.5 * (rho_i + rho_j))
    return -mass_j * pi_ij * grad_factor


@njit(cache=True, inline="always")
def laminar_viscosity_morris(mass_j, mu_ij, rho_i, rho_j, r2, h, grad_factor):
    """Morris, Fox & Zhu (1997) viscous term: dv_i/dt += m_j 2 mu_ij / (rho_i rho_j)
    (r.grad W)/(r^2 + 0.01 h^2) v_ij, with r.grad W = F r^2 and mu_ij the pair's viscosity
    (one of the means below; Morris's own is the arithmetic). Returns the scalar that multiplies
    v_ij = v_i - v_j."""
    return mass_j * 2.0 * mu_ij / (rho_i * rho_j) * grad_factor * r2 / (r2 + 0.01 * h * h)


@njit(cache=True, inline="always")
def arithmetic_mean_viscosity(mu_i, mu_j):
    """mu_ij = (mu_i + mu_j) / 2 (Morris et al. 1997)."""
    return 0.5 * (mu_i + mu_j)


@njit(cache=True, inline="always")
def harmonic_mean_viscosity(mu_i, mu_j):
    """mu_ij = 2 mu_i mu_j / (mu_i + mu_j) (Cleary & Monaghan 1999, J. Comput. Phys. 148, for a
    conductivity): the flux between two layers in series is set by the harmonic mean, so a
    plug's edge, where mu_eff changes 26-fold over h, is not over-damped (docs/model.md).
    Zero where both are zero."""
    total = mu_i + mu_j
    if total <= 0.0:
        return 0.0
    return 2.0 * mu_i * mu_j / total


@njit(cache=True, inline="always")
def hydrostatic_extrapolation(p_j, rho_j, g_minus_a_dot_r):
    """Adami, Hu & Adams (2012) Eq. 27, one neighbour's share: P_j + rho_j (g - a_w).(x_w - x_j).
    Summed with weights W_wj / sum W_wj it gives the wall pressure (or a pressure probe)."""
    return p_j + rho_j * g_minus_a_dot_r


@njit(cache=True, inline="always")
def pair_mass_and_density(mass, rho, porosity, kind):
    """The mass and density a particle enters the averaged pair sums with (docs/model.md,
    locally averaged fluid): a fluid particle carries its own mass and its superficial density
    eps rho (the state's rho); a boundary particle, whose state holds the water's intrinsic
    density, enters as water at the local fluid fraction: (eps m, eps rho), so that its volume
    m / rho is unchanged. With eps = 1 (clear water, the paper's model) both are the state's."""
    if kind == FLUID:
        return mass, rho
    return porosity * mass, porosity * rho


@njit(cache=True, inline="always")
def intrinsic_density(rho, porosity, kind):
    """The water's own density: rho / eps for a fluid particle (its state holds eps rho), the
    state's rho for a boundary particle (set from the extrapolated pressure)."""
    if kind == FLUID:
        return rho / porosity
    return rho
