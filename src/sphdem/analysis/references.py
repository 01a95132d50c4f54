"""Analytic solutions and measured data the tests verify against (docs/analytic.md; the measured
data in sphdem/data)."""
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


def couette_startup_velocity(z, half_width, wall_speed, kinematic_viscosity, time, terms=400):
    """Couette start-up between plates at z = -d (at rest) and z = +d (sliding at U from t = 0),
    by separation of variables (docs/analytic.md): with eta = (z + d)/H, H = 2d,
    u = U eta + sum_n 2 U (-1)^n / (n pi) sin(n pi eta) exp(-n^2 pi^2 nu t / H^2)."""
    height = 2.0 * half_width
    eta = (np.asarray(z, dtype=float) + half_width) / height
    n = np.arange(1, terms + 1)[:, None]
    modes = (2.0 * (-1.0) ** n / (n * np.pi) * np.sin(n * np.pi * eta)
             * np.exp(-(n * np.pi) ** 2 * kinematic_viscosity * time / height**2))
    return wall_speed * (eta + modes.sum(axis=0))


def papanastasiou_channel_velocity(z, half_width, pressure_gradient, plastic_viscosity,
                                   yield_stress, regularisation, max_viscosity=None,
                                   samples=4001):
    """Steady channel flow of the regularised Bingham fluid (Eq. 15) itself, by quadrature
    (docs/analytic.md): the shear stress is G |z| by the momentum balance, so the shear rate
    solves tau_y (1 - exp(-m gamma)) + mu_p gamma = G |z| (bisection, the left side rises with
    gamma), and u(z) = integral from |z| to d of gamma. It tends to the Bingham profile as
    m G d / mu_p grows (plug speed 4 mu_p / (m G d) above it). With max_viscosity the stress is
    min(that, mu_max gamma), the law of rheology.max_viscosity (still rising with gamma)."""
    s = np.linspace(0.0, half_width, samples)
    stress = pressure_gradient * s
    lo, hi = np.zeros_like(s), stress / plastic_viscosity
    for _ in range(100):
        mid = 0.5 * (lo + hi)
        law = yield_stress * (1.0 - np.exp(-regularisation * mid)) + plastic_viscosity * mid
        if max_viscosity is not None:
            law = np.minimum(law, max_viscosity * mid)
        above = law > stress
        hi, lo = np.where(above, mid, hi), np.where(above, lo, mid)
    rate = 0.5 * (lo + hi)
    steps = 0.5 * (rate[1:] + rate[:-1]) * np.diff(s)
    u = np.concatenate([np.cumsum(steps[::-1])[::-1], [0.0]])
    return np.interp(np.abs(np.asarray(z)), s, u)


def bingham_channel_velocity(z, half_width, pressure_gradient, plastic_viscosity, yield_stress):
    """Bingham plug flow between plates (docs/analytic.md): plug |z| <= y0 = tau_y / G moves at
    G (d - y0)^2 / (2 mu_p); outside, u = [G (d^2 - z^2)/2 - tau_y (d - |z|)] / mu_p."""
    z = np.abs(np.asarray(z))
    d, G, mu, ty = half_width, pressure_gradient, plastic_viscosity, yield_stress
    y0 = ty / G
    sheared = (G * (d**2 - z**2) / 2 - ty * (d - z)) / mu
    return np.where(z > y0, sheared, G * (d - y0) ** 2 / (2 * mu))


def biviscous_channel_velocity(z, half_width, pressure_gradient, plastic_viscosity,
                               yield_stress, max_viscosity):
    """Channel flow of the bi-viscous fluid (Beverly & Tanner 1992, J. Non-Newtonian Fluid Mech.
    42; docs/analytic.md): tau = mu_max gamma below the stress tau_c = tau_y mu_max /
    (mu_max - mu_p), tau = tau_y + mu_p gamma above. With the shear stress G |z|, the sheared
    zone |z| > z_c = tau_c / G has the Bingham profile, and the core creeps inside it:
    u = u(z_c) + G (z_c^2 - z^2) / (2 mu_max). It is the Bingham solution as mu_max -> inf."""
    z = np.abs(np.asarray(z))
    d, G, mu, ty = half_width, pressure_gradient, plastic_viscosity, yield_stress
    zc = min(ty * max_viscosity / (max_viscosity - mu) / G, d)

    def sheared(x):
        return (G * (d**2 - x**2) / 2 - ty * (d - x)) / mu

    core = sheared(zc) + G * (zc**2 - z**2) / (2 * max_viscosity)
    return np.where(z > zc, sheared(z), core)


def relative_l2(numerical, exact) -> float:
    numerical, exact = np.asarray(numerical), np.asarray(exact)
    return float(np.sqrt(np.sum((numerical - exact) ** 2) / np.sum(exact**2)))


def lube_runout_ratio(aspect: float) -> float:
    """Lube et al. (2005), quasi-2D collapse: (L_inf - L0)/L0 = 1.2 a for a < 1.8 and
    1.9 a^(2/3) for a > 2.8 (docs/analytic.md); between the two the curves are joined linearly."""
    if aspect < 1.8:
        return 1.2 * aspect
    if aspect > 2.8:
        return 1.9 * aspect ** (2.0 / 3.0)
    lo, hi = 1.2 * 1.8, 1.9 * 2.8 ** (2.0 / 3.0)
    return lo + (hi - lo) * (aspect - 1.8) / (2.8 - 1.8)


def _bisect(excess, lo, hi, iterations=200):
    """The root of a function that is positive below it and negative above."""
    for _ in range(iterations):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if excess(mid) > 0 else (lo, mid)
    return 0.5 * (lo + hi)


def terminal_velocity(diameter, viscosity, grain_density, fluid_density=1000.0, gravity=9.81):
    """Terminal velocity of a lone sphere: (rho_s - rho_f) g pi d^3/6 = 1/2 rho_f Cd pi d^2/4 u^2
    with the Schiller-Naumann Cd of coupling/laws.py (docs/analytic.md)."""
    from ..coupling.laws import drag_coefficient

    def excess(u):
        re = fluid_density * u * diameter / viscosity
        return ((grain_density - fluid_density) * gravity * diameter / 6.0
                - 0.5 * fluid_density * drag_coefficient(re) * u * u / 4.0)
    return _bisect(excess, 1e-12, 100.0)


def richardson_zaki_exponent(reynolds):
    """n of u = u_t (1 - phi)^n, from the single-particle Re at terminal velocity (docs/analytic.md)."""
    if reynolds < 0.2:
        return 4.65
    if reynolds < 1.0:
        return 4.4 * reynolds**-0.03
    if reynolds < 500.0:
        return 4.4 * reynolds**-0.1
    return 2.4


def closure_slip(porosity, buoyancy_density, viscosity, diameter, grain_density,
                 fluid_density=1000.0, gravity=9.81):
    """The steady slip s of sphdem's closure: zeta(eps, s; mu_mix) s = g (rho_s - rho_b), with
    rho_b g the buoyancy per unit volume from the mixture's pressure gradient."""
    from ..coupling.laws import gidaspow_exchange

    target = gravity * (grain_density - buoyancy_density)
    return _bisect(lambda s: target - gidaspow_exchange(porosity, s, diameter, fluid_density,
                                                        viscosity) * s, 0.0, 10.0)


#: the final maximum scour depth of the wall-jet experiment (Khanpour et al. 2016, as the paper
#: quotes it for Fig. 9's D / D_final) [m]
MEASURED_SCOUR_DEPTH = 0.02
