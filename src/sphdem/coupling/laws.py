"""Laws of the fluid-grain coupling, one scalar function each (docs/paper_model.md 4, paper Eqs. 16-17,
28-34). Porosity means the void fraction throughout."""
import math

from numba import njit

#: Reynolds number above which the drag coefficient is constant (Newton regime, Eq. 32)
NEWTON_REYNOLDS = 1000.0
#: the constant drag coefficient of the Newton regime (Eq. 32)
NEWTON_DRAG_COEFFICIENT = 0.42
#: porosity at which Gidaspow's model switches from Ergun to Wen-Yu (Eq. 28)
GIDASPOW_SWITCH = 0.8
#: the two branches are blended over eps in 0.8 -/+ this (docs/model.md gives the bound it keeps)
BLEND_HALF_WIDTH = 0.02
#: Wen & Yu (1966) porosity exponent
WEN_YU_EXPONENT = -1.65
#: buoyancy_gradient = "auto": the water's own pressure acceleration is used alone where the
#: water fills at least FULL_SUPPORT_SHARE of a grain's kernel support (sum W V_i), the linear
#: fit alone below CUT_SUPPORT_SHARE (a bed, a wall or the free surface cuts the support), and
#: a linear blend between (no jump in the force as a grain crosses over)
FULL_SUPPORT_SHARE = 0.97
CUT_SUPPORT_SHARE = 0.90
#: buoyancy_gradient codes passed to the loops
BUOYANCY_FIT, BUOYANCY_WATER, BUOYANCY_AUTO = 0, 1, 2
#: how a grain's porosity is taken (CouplingParams.porosity_form): the kernel sum of the other
#: grains against the kernel's full volume (the paper's model), or the water's eps field at the
#: grain (the averaged model, GrainFluidFields.eps_bar)
POROSITY_KERNEL, POROSITY_MIXTURE = 0, 1
#: coupling.mobilisation codes passed to the loops: a grain yielding in a contact counts as
#: carried ("sliding", the paper's words), or only if it also moves ("moving")
MOBILISED_SLIDING, MOBILISED_MOVING = 0, 1


@njit(cache=True, inline="always")
def grain_at_rest(free, contacts, sliding):
    """A grain held in the bed (docs/paper_model.md 4.4): fixed, or free with a contact and
    none on the Coulomb limit."""
    return not free or (contacts > 0 and sliding == 0)


@njit(cache=True, inline="always")
def grain_slow_in_bed(free, contacts, speed, rest_speed):
    """coupling.bed_rest_rule = 'slow' (docs/model.md): a grain makes the bed when it is fixed,
    or free with a contact and slower than `rest_speed`."""
    return not free or (contacts > 0 and speed < rest_speed)


@njit(cache=True, inline="always")
def grain_mobilised(exposed, free, contacts, sliding, speed, rule, mobilised_speed):
    """docs/paper_model.md 4.4: a grain counts in alpha_s (Eq. 17) when a fluid particle lies
    within 2h (`exposed`) and it yields: not at rest (grain_at_rest). With rule =
    MOBILISED_MOVING a yielding grain that still has a contact counts only if it is faster than
    `mobilised_speed` (a resting bed flickers on the Coulomb limit without moving)."""
    if not exposed or grain_at_rest(free, contacts, sliding):
        return False
    return rule != MOBILISED_MOVING or contacts == 0 or speed > mobilised_speed


@njit(cache=True, inline="always")
def schiller_naumann_factor(reynolds):
    """1 + 0.15 Re^0.687 (Schiller & Naumann 1933). The paper prints 0.681; 0.687 is the
    published exponent (docs/paper_model.md 4.2)."""
    return 1.0 + 0.15 * reynolds**0.687


@njit(cache=True)
def drag_coefficient(reynolds):
    """Cd = 24/Re (1 + 0.15 Re^0.687) for Re <= 1000, 0.42 above (Eq. 32)."""
    if reynolds > NEWTON_REYNOLDS:
        return NEWTON_DRAG_COEFFICIENT
    return 24.0 / reynolds * schiller_naumann_factor(reynolds)


@njit(cache=True, inline="always")
def particle_reynolds(porosity, density, diameter, slip_speed, viscosity):
    """Re = eps rho d |u_bar - u_k| / mu_mix (Eq. 31)."""
    return porosity * density * diameter * slip_speed / viscosity


@njit(cache=True, inline="always")
def ergun_exchange(porosity, slip_speed, diameter, density, viscosity):
    """Ergun branch (eps <= 0.8), per unit grain volume:
    zeta = 150 (1 - eps)/eps mu/d^2 + 1.75 rho |du| / d (Eq. 29 divided by 1 - eps)."""
    return (150.0 * (1.0 - porosity) / porosity * viscosity / (diameter * diameter)
            + 1.75 * density * slip_speed / diameter)


@njit(cache=True, inline="always")
def wen_yu_exchange(porosity, slip_speed, diameter, density, viscosity):
    """Wen-Yu branch (eps > 0.8), per unit grain volume:
    zeta = 0.75 Cd rho |du| eps^-1.65 / d (Eq. 29 divided by 1 - eps). Cd |du| is written out
    so that it stays finite as |du| -> 0: 24 mu (1 + 0.15 Re^0.687) / (eps rho d)."""
    reynolds = particle_reynolds(porosity, density, diameter, slip_speed, viscosity)
    if reynolds > NEWTON_REYNOLDS:
        cd_slip = NEWTON_DRAG_COEFFICIENT * slip_speed
    else:
        cd_slip = 24.0 * viscosity / (porosity * density * diameter) \
            * schiller_naumann_factor(reynolds)
    return 0.75 * cd_slip * density * porosity**WEN_YU_EXPONENT / diameter


@njit(cache=True, inline="always")
def ergun_share(porosity):
    """Weight of the Ergun branch: 1 below 0.8 - w, 0 above 0.8 + w, and the smoothstep
    1 - (3 t^2 - 2 t^3), t = (eps - 0.8 + w) / 2w, between (w = BLEND_HALF_WIDTH). Each branch
    holds exactly outside the window, and a grain crossing eps = 0.8 feels no jump
    (docs/model.md states the bound)."""
    t = (porosity - GIDASPOW_SWITCH + BLEND_HALF_WIDTH) / (2.0 * BLEND_HALF_WIDTH)
    if t <= 0.0:
        return 1.0
    if t >= 1.0:
        return 0.0
    return 1.0 - t * t * (3.0 - 2.0 * t)


@njit(cache=True)
def gidaspow_exchange(porosity, slip_speed, diameter, density, viscosity):
    """zeta of F_d = V_k zeta (u_bar - u_k) (Eqs. 28-32, Gidaspow's model per particle)."""
    share = ergun_share(porosity)
    return (share * ergun_exchange(porosity, slip_speed, diameter, density, viscosity)
            + (1.0 - share) * wen_yu_exchange(porosity, slip_speed, diameter, density, viscosity))


@njit(cache=True, inline="always")
def local_porosity(grain_sum, floor):
    """eps_k = 1 - sum_{l != k} W_kl V_l, the void fraction around grain k (Eq. 30 read as the
    void fraction; docs/model.md says why the grain sum is taken against the kernel's full
    volume rather than against the fluid sum of docs/paper_model.md 4.1). Kept at least `floor`."""
    return max(1.0 - grain_sum, floor)


@njit(cache=True)
def mixture_porosity(solid_sum, mixture_sum, floor):
    """eps = 1 - solid_sum / mixture_sum: the grains' volume in the support, sum_k W V_k, over
    the share of the support that the mixture may fill, 1 - sum_w W V_w over the walls
    (averaged model, docs/model.md). Where a wall cuts the support, both are cut alike, so a
    bed on a floor keeps its porosity down to the floor. No grain in the support: exactly 1.
    Kept at least `floor`."""
    if solid_sum <= 0.0 or mixture_sum <= 0.0:
        return 1.0
    return max(1.0 - solid_sum / mixture_sum, floor)


@njit(cache=True, inline="always")
def fluid_inertia_per_grain_volume(density, porosity):
    """rho eps / (1 - eps): the water's mass per unit grain volume around a grain. The drag's
    reaction relaxes the water in the time this over zeta (averaged model: the pore water is
    the lighter side in a packed bed)."""
    return density * porosity / (1.0 - porosity)


@njit(cache=True, inline="always")
def drag_relaxation_time(density, exchange):
    """tau = rho / zeta: the time in which the drag F_d = V zeta du brings a body of density rho
    to the fluid's speed (used for the step limit of a drag held fixed through a step)."""
    if exchange <= 0.0:
        return math.inf
    return density / exchange


@njit(cache=True, inline="always")
def suspended_fraction(mobilised_volume, total_volume):
    """alpha_s,i = sum of V_k over mobilised grains within 2h / sum of V over every particle
    within 2h (Eq. 17, docs/paper_model.md 4.4)."""
    if total_volume <= 0.0:
        return 0.0
    return mobilised_volume / total_volume


def fluid_side_volume(grain_volume: float, slab_thickness: float, dim: int) -> float:
    """The volume a grain stands for in fluid sums: V_k in 3D, V_k / t per unit depth in 2D
    (a monolayer in a slab of thickness t, docs/paper_model.md 3)."""
    return grain_volume / slab_thickness if dim == 2 else grain_volume


def ergun_permeability(porosity: float, diameter: float) -> float:
    """A packed bed's Darcy permeability from Ergun's (1952) viscous term,
    k = eps^3 d^2 / (150 (1 - eps)^2) [m^2]: dP/L = mu U / k as Re -> 0 (d the Sauter mean
    diameter of a mixed bed)."""
    return porosity**3 * diameter**2 / (150.0 * (1.0 - porosity) ** 2)


def kozeny_carman_permeability(porosity: float, diameter: float) -> float:
    """Carman (1937): k = eps^3 d^2 / (180 (1 - eps)^2) [m^2], for spheres of diameter d."""
    return porosity**3 * diameter**2 / (180.0 * (1.0 - porosity) ** 2)


def sauter_diameter(radius) -> float:
    """d32 = sum d^3 / sum d^2: the diameter with a mixed bed's surface per volume."""
    return float(2.0 * (radius**3).sum() / (radius**2).sum())


@njit(cache=True, inline="always")
def displaced_water_relief(fx, fy, fz, rest_density, grain_volume, gx, gy, gz):
    """The force a grain hands back to the water, F_k + rho0 V_k g, when the water it displaces
    is taken off the water's weight. sphdem's water fills the grains' volume too; returning
    -F_k alone makes the water carry the grain's weight as well as its own over that volume,
    so the mixture's pressure gradient is (rho_f + phi rho_s) g, not
    (rho_f + phi (rho_s - rho_f)) g, and a grain as dense as the water lifts itself
    (docs/model.md, no volume exclusion). The term is an external force (gravity), zero without
    gravity, so the fluid-grain momentum exchange stays exact. In still water F_k = -rho0 V_k g
    (Archimedes) and nothing is handed back."""
    weight = rest_density * grain_volume
    return fx + weight * gx, fy + weight * gy, fz + weight * gz


@njit(cache=True, inline="always")
def water_gradient_share(mode, fluid_share):
    """The weight of the water's own pressure acceleration in the buoyancy's gradient, against
    the linear fit's (1 - it): 0 for "fit", 1 for "water"; for "auto" 1 where the water fills
    the grain's support (sum W V_i >= FULL_SUPPORT_SHARE), 0 where the support is cut
    (<= CUT_SUPPORT_SHARE), linear between. The water's own acceleration is exact for water at
    rest (the fit inherits the WCSPH hydrostatic field's +1.5% steepness) but noisy where the
    support is cut, where the fit is exact for any linear field (docs/model.md)."""
    if mode == BUOYANCY_FIT:
        return 0.0
    if mode == BUOYANCY_WATER:
        return 1.0
    share = (fluid_share - CUT_SUPPORT_SHARE) / (FULL_SUPPORT_SHARE - CUT_SUPPORT_SHARE)
    return min(1.0, max(0.0, share))
