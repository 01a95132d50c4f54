"""Analytic solutions and measured data the fluid is verified against (shared/reference)."""
from importlib import resources

import numpy as np


def martin_moyce_1952() -> np.ndarray:
    """Martin & Moyce (1952) Fig. 3, n^2 = 2: columns T = t sqrt(2g/a), Z = z/a."""
    text = (resources.files("sphdem") / "data" / "dam_break_martin_moyce_1952.csv").read_text()
    return np.loadtxt(text.splitlines(), delimiter=",", comments="#", skiprows=4)


def front_error_vs_martin_moyce(time, front, column_width, gravity=9.81, t_max=3.0):
    """Mean relative error of the surge front Z(T) against Martin & Moyce for T <= t_max,
    with the simulated front interpolated at the measured times. Returns (error, table)."""
    ref = martin_moyce_1952()
    ref = ref[ref[:, 0] <= t_max]
    T = np.asarray(time) * np.sqrt(2 * gravity / column_width)
    Z = np.asarray(front) / column_width
    Zs = np.interp(ref[:, 0], T, Z)
    return float(np.mean(np.abs(Zs - ref[:, 1]) / ref[:, 1])), np.column_stack([ref, Zs])


def poiseuille_velocity(z, half_width, body_force, kinematic_viscosity):
    """Plane Poiseuille: u(z) = F (d^2 - z^2) / (2 nu)."""
    return body_force * (half_width**2 - np.asarray(z) ** 2) / (2 * kinematic_viscosity)


def bingham_channel_velocity(z, half_width, pressure_gradient, plastic_viscosity, yield_stress):
    """Bingham plug flow between plates (ANALYTIC.md): plug |z| <= y0 = tau_y / G moves at
    G (d - y0)^2 / (2 mu_p); outside, u = [G (d^2 - z^2)/2 - tau_y (d - |z|)] / mu_p."""
    z = np.abs(np.asarray(z))
    d, G, mu, ty = half_width, pressure_gradient, plastic_viscosity, yield_stress
    y0 = ty / G
    sheared = (G * (d**2 - z**2) / 2 - ty * (d - z)) / mu
    return np.where(z > y0, sheared, G * (d - y0) ** 2 / (2 * mu))


def relative_l2(numerical, exact) -> float:
    numerical, exact = np.asarray(numerical), np.asarray(exact)
    return float(np.sqrt(np.sum((numerical - exact) ** 2) / np.sum(exact**2)))


def lube_runout_ratio(aspect: float) -> float:
    """Lube et al. (2005), quasi-2D collapse: (L_inf - L0)/L0 = 1.2 a for a < 1.8 and
    1.9 a^(2/3) for a > 2.8 (ANALYTIC.md); between the two the curves are joined linearly."""
    if aspect < 1.8:
        return 1.2 * aspect
    if aspect > 2.8:
        return 1.9 * aspect ** (2.0 / 3.0)
    lo, hi = 1.2 * 1.8, 1.9 * 2.8 ** (2.0 / 3.0)
    return lo + (hi - lo) * (aspect - 1.8) / (2.8 - 1.8)
