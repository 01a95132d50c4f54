"""Drag closures: zeta(eps, |du|, d, rho, mu) of F_d = V_k zeta (u_bar - u_k), the drag per unit
grain volume and unit slip, one scalar law each. The pressure-gradient (buoyancy) force is not
part of any of them: it is Eq. 33's -V grad P, applied beside the drag.

`coupling.drag` picks one by name from DRAG_LAWS; the record carries its code (DRAG_CODES),
drag_exchange calls the law of a code, and the force loop is compiled for each code it meets
(compiled.PerChoice), so no switch is evaluated per grain. (A law passed to the loop as an
argument, or held in a closure, makes the loop's key differ in every process, because a Numba
dispatcher pickles with a random id: the disk cache then never matches, the loop is compiled
again in every run, and its cache index grows until an old entry fails to pickle.) A new
closure is its law here, its entries in DRAG_LAWS, DRAG_CODES and drag_exchange, and its name in
the schema's `coupling.drag` (tests/unit/test_drag_closures.py holds the four equal).

Reynolds numbers: Re = eps rho d |du| / mu (Eq. 31), the superficial slip's, in every closure."""
import math

from numba import njit

from .laws import gidaspow_exchange, particle_reynolds

#: Di Felice (1994): Cd = (DALLAVALLE_A + DALLAVALLE_B / sqrt(Re))^2 (Dallavalle 1948)
DALLAVALLE_A = 0.63
DALLAVALLE_B = 4.8
#: Di Felice (1994): chi = CHI_BASE - CHI_DEPTH exp(-(CHI_CENTRE - log10 Re)^2 / 2)
CHI_BASE = 3.7
CHI_DEPTH = 0.65
CHI_CENTRE = 1.5
#: Stokes drag per unit grain volume is STOKES_EXCHANGE mu / d^2 (3 pi mu d / (pi d^3 / 6))
STOKES_EXCHANGE = 18.0


@njit(cache=True, inline="always")
def di_felice_exponent(reynolds):
    """chi = 3.7 - 0.65 exp(-(1.5 - log10 Re)^2 / 2) (Di Felice 1994, Int. J. Multiphase Flow
    20, Eq. 12): 3.7 at low and high Re, 3.05 at Re = 10^1.5. Re = 0 gives the limit 3.7."""
    if reynolds <= 0.0:
        return CHI_BASE
    t = CHI_CENTRE - math.log10(reynolds)
    return CHI_BASE - CHI_DEPTH * math.exp(-0.5 * t * t)


@njit(cache=True, inline="always")
def dallavalle_cd_slip(porosity, slip_speed, diameter, density, viscosity):
    """Cd |du| with Cd = (0.63 + 4.8 / sqrt(Re))^2 (Dallavalle 1948, as Di Felice 1994 uses it),
    written as (0.63 sqrt|du| + 4.8 sqrt(mu / (eps rho d)))^2 so that it stays finite as
    |du| -> 0 (Cd |du| -> 23.04 mu / (eps rho d))."""
    root = (DALLAVALLE_A * math.sqrt(slip_speed)
            + DALLAVALLE_B * math.sqrt(viscosity / (porosity * density * diameter)))
    return root * root


@njit(cache=True)
def di_felice_exchange(porosity, slip_speed, diameter, density, viscosity):
    """Di Felice (1994): F_d = 1/2 Cd rho (pi d^2 / 4) eps^2 |du| du eps^-chi, per unit grain
    volume zeta = 3/4 Cd rho |du| eps^(2 - chi) / d, with Dallavalle's Cd and chi at
    Re = eps rho d |du| / mu."""
    reynolds = particle_reynolds(porosity, density, diameter, slip_speed, viscosity)
    chi = di_felice_exponent(reynolds)
    return (0.75 * dallavalle_cd_slip(porosity, slip_speed, diameter, density, viscosity)
            * density * porosity ** (2.0 - chi) / diameter)


@njit(cache=True, inline="always")
def beetstra_drag_factor(porosity, reynolds):
    """F = F_d / (3 pi mu d eps |du|) of Beetstra, van der Hoef & Kuipers (2007, AIChE J. 53,
    Eq. 9), phi = 1 - eps:
    F = 10 phi / eps^2 + eps^2 (1 + 1.5 sqrt(phi))
        + 0.413 Re / (24 eps^2) (1/eps + 3 eps phi + 8.4 Re^-0.343)
          / (1 + 10^(3 phi) Re^-(1 + 4 phi)/2).
    The inertial part tends to 0 as Re -> 0 (Re = 0 gives it as 0); F -> 1 for a lone grain in
    Stokes flow."""
    solid = 1.0 - porosity
    eps2 = porosity * porosity
    viscous = 10.0 * solid / eps2 + eps2 * (1.0 + 1.5 * math.sqrt(solid))
    if reynolds <= 0.0:
        return viscous
    inertial = (0.413 * reynolds / (24.0 * eps2)
                * (1.0 / porosity + 3.0 * porosity * solid + 8.4 * reynolds ** -0.343)
                / (1.0 + 10.0 ** (3.0 * solid) * reynolds ** (-0.5 * (1.0 + 4.0 * solid))))
    return viscous + inertial


@njit(cache=True)
def beetstra_exchange(porosity, slip_speed, diameter, density, viscosity):
    """Beetstra et al. (2007): F_d = 3 pi mu d eps |du| F(eps, Re), per unit grain volume
    zeta = 18 mu eps F / d^2 (STOKES_EXCHANGE: Stokes drag at eps = 1 and Re -> 0)."""
    reynolds = particle_reynolds(porosity, density, diameter, slip_speed, viscosity)
    return (STOKES_EXCHANGE * viscosity * porosity * beetstra_drag_factor(porosity, reynolds)
            / (diameter * diameter))


@njit(cache=True)
def no_drag(porosity, slip_speed, diameter, density, viscosity):
    """coupling.drag = "none": zeta = 0 (the grains feel buoyancy and contacts only)."""
    return 0.0


#: coupling.drag -> its law (the schema's Literal lists the same names; a test holds them equal)
DRAG_LAWS = {"gidaspow": gidaspow_exchange, "di-felice": di_felice_exchange,
             "beetstra": beetstra_exchange, "none": no_drag}


#: each closure's code in CouplingParams.drag, as drag_exchange reads it
GIDASPOW, DI_FELICE, BEETSTRA, NO_DRAG = range(4)
DRAG_CODES = {"gidaspow": GIDASPOW, "di-felice": DI_FELICE, "beetstra": BEETSTRA,
              "none": NO_DRAG}


@njit(cache=True, inline="always")
def drag_exchange(code, porosity, slip_speed, diameter, density, viscosity):
    """zeta of the closure whose DRAG_CODES entry is `code` (a constant in the force loop, which
    is compiled per code, so that the other branches fall away)."""
    if code == GIDASPOW:
        return gidaspow_exchange(porosity, slip_speed, diameter, density, viscosity)
    if code == DI_FELICE:
        return di_felice_exchange(porosity, slip_speed, diameter, density, viscosity)
    if code == BEETSTRA:
        return beetstra_exchange(porosity, slip_speed, diameter, density, viscosity)
    return no_drag(porosity, slip_speed, diameter, density, viscosity)


def drag_code(name: str) -> int:
    """CouplingParams.drag of coupling.drag = name."""
    try:
        return DRAG_CODES[name]
    except KeyError:
        raise ValueError(f"coupling.drag = {name!r}: one of {', '.join(DRAG_LAWS)}") from None


def drag_law(name: str):
    """The law of coupling.drag = name."""
    drag_code(name)  # the error names the choices
    return DRAG_LAWS[name]
