"""Equation of state of the weakly compressible fluid (paper Eq. 18) and the sound-speed rule."""
import math

from numba import njit


@njit(cache=True)
def tait_pressure(density, rest_density, stiffness_b, exponent, background):
    """Tait equation, Eq. 18: P = B [(rho/rho0)^lambda - 1] + P_b, B = c0^2 rho0 / lambda.
    P_b is an optional background pressure (0 in free-surface flows) that keeps confined flows
    free of the tensile instability."""
    return stiffness_b * ((density / rest_density) ** exponent - 1.0) + background


@njit(cache=True)
def tait_density(pressure, rest_density, stiffness_b, exponent, background):
    """Inverse of Eq. 18: rho = rho0 (1 + (P - P_b)/B)^(1/lambda); the base is floored at a tiny
    positive value so that a strong tension cannot give a NaN."""
    base = 1.0 + (pressure - background) / stiffness_b
    if base < 1e-6:
        base = 1e-6
    return rest_density * base ** (1.0 / exponent)


def tait_stiffness(sound_speed: float, rest_density: float, exponent: float) -> float:
    """B = c0^2 rho0 / lambda (Eq. 18)."""
    return sound_speed**2 * rest_density / exponent


def default_sound_speed(gravity: float, water_height: float, velocity_scale: float = 0.0) -> float:
    """c0 = 10 max(sqrt(2 g H), u_ref): the paper's rule c0 >= 10 u_max (Eq. 18 text), with the
    free-fall speed of the highest water column as the expected maximum (docs/paper_model.md 1)."""
    return 10.0 * max(math.sqrt(2.0 * abs(gravity) * water_height), velocity_scale)
