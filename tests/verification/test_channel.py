"""Poiseuille, Couette start-up and Bingham plug flow in the periodic channel against the
analytic profiles (docs/analytic.md), with the Morris and the stress-tensor viscous operators,
in 2D and 3D, between Adami walls."""
import json

import numpy as np
import pytest
import tomllib

from sphdem.analysis.references import (biviscous_channel_velocity, bingham_channel_velocity,
                                        couette_startup_velocity, papanastasiou_channel_velocity,
                                        poiseuille_velocity, relative_l2)

#: a 3D channel of the smallest periodic extent the neighbour search allows (3 interaction
#: radii, 10 dx at 20 particles per half-width), so that the 3D runs fit the test budget
THIN_3D = ("case.dim=3", "geometry.length=0.005", "geometry.depth=0.005")


def load_profile(out):
    z, u = np.loadtxt(out / "profile.csv", delimiter=",", skiprows=1).T
    case = tomllib.loads((out / "case.toml").read_text())
    return z, u, case


def poiseuille_error(run_case, *overrides):
    summary, out = run_case("poiseuille", "output.vtk=false", *overrides)
    assert summary["status"] == "completed"
    z, u, case = load_profile(out)
    g = case["geometry"]
    nu = case["fluid"]["viscosity"] / case["fluid"]["rest_density"]
    return relative_l2(u, poiseuille_velocity(z, g["half_width"], g["body_force"], nu))


@pytest.mark.parametrize("operator", ["morris", "stress"])
def test_poiseuille_steady_profile(run_case, operator):
    assert poiseuille_error(run_case, f"sph.viscous_operator={operator}") < 0.02


@pytest.mark.long  # 8.3 min in a cold CI cache (session 15)
def test_poiseuille_steady_profile_3d(run_case):
    assert poiseuille_error(run_case, "sph.viscous_operator=stress", *THIN_3D) < 0.02


def couette_error(run_case, *overrides):
    summary, out = run_case("couette", "output.vtk=false", *overrides)
    assert summary["status"] == "completed"
    z, u, case = load_profile(out)
    g = case["geometry"]
    nu = case["fluid"]["viscosity"] / case["fluid"]["rest_density"]
    time = json.loads((out / "summary.json").read_text())["time"]
    return relative_l2(u, couette_startup_velocity(z, g["half_width"], g["wall_speed"], nu, time))


@pytest.mark.parametrize("end", [1.6, 8.0])  # 0.02 and 0.1 H^2/nu
def test_couette_start_up(run_case, end):
    assert couette_error(run_case, f"time.end={end}") < 0.02


@pytest.mark.long  # 1.3 min in a cold CI cache (session 15)
def test_couette_start_up_3d(run_case):
    assert couette_error(run_case, *THIN_3D) < 0.02


def bingham_errors(out):
    """(plug speed, plug half-width, profile L2) against the ideal Bingham solution, and the
    profile L2 against the regularised model's own (Papanastasiou, by quadrature)."""
    z, u, case = load_profile(out)
    g = case["geometry"]
    G = case["fluid"]["rest_density"] * g["body_force"]
    mu = case["fluid"]["viscosity"]
    tau = case["rheology"]["yield_stress"]
    d = g["half_width"]
    y0 = tau / G
    exact_plug = G * (d - y0) ** 2 / (2 * mu)
    plug = np.abs(z) < 0.5 * y0
    plug_error = (u[plug].mean() - exact_plug) / exact_plug
    # plug half-width: zero of the straight line fitted to du/dz in the sheared zone
    order = np.argsort(z)
    z, u = z[order], u[order]
    zc = 0.5 * (z[1:] + z[:-1])
    slope = np.abs(np.diff(u) / np.diff(z))
    sheared = (np.abs(zc) > y0 + 0.15 * (d - y0)) & (np.abs(zc) < d - 0.15 * (d - y0))
    k, c = np.polyfit(np.abs(zc[sheared]), slope[sheared], 1)
    width_error = (-c / k - y0) / y0
    ideal = relative_l2(u, bingham_channel_velocity(z, d, G, mu, tau))
    regularised = relative_l2(u, papanastasiou_channel_velocity(
        z, d, G, mu, tau, case["rheology"]["regularisation"]))
    return plug_error, width_error, ideal, regularised


def assert_bingham_plug(summary, out):
    """Issue 19's bars for the plug at 10 particles per half-width: plug velocity and plug
    half-width within 3% of the ideal Bingham fluid's, the profile's L2 below 5%."""
    assert summary["status"] == "completed"
    plug, width, ideal, regularised = bingham_errors(out)
    assert abs(plug) < 0.03, plug
    assert abs(width) < 0.03, width
    assert ideal < 0.05, ideal
    # the regularised model's own profile: 8% above the ideal in the plug at m G d/mu_p = 50
    assert regularised < 0.08, regularised


@pytest.mark.long  # 85 and 90 s in a cold CI cache (session 15)
@pytest.mark.parametrize("operator", ["morris", "stress"])
def test_bingham_plug(run_case, operator):
    assert_bingham_plug(*run_case("bingham-poiseuille", "output.vtk=false",
                                  f"sph.viscous_operator={operator}"))


#: a slab of 9 x 9 particles across the periodic x and y (the case's h needs 3 radii, 8.6 mm)
BINGHAM_3D = ("case.dim=3", "geometry.length=0.009", "geometry.depth=0.009")


@pytest.mark.long  # 9.5 min with a warm cache (session 19: 29,253 steps of 1,620 fluid particles)
def test_bingham_plug_3d(run_case):
    """The stress operator in 3D with the Adami walls (issue 19, item 1): measured +2.37% plug
    velocity, -2.06% plug half-width, L2 3.86% (session 19)."""
    assert_bingham_plug(*run_case("bingham-poiseuille", "output.vtk=false",
                                  "sph.viscous_operator=stress", *BINGHAM_3D))


@pytest.mark.slow
def test_bounded_bingham_creeps_as_the_biviscous_fluid(run_case):
    """rheology.max_viscosity = 10 mu_p at m = 1000 s is the bi-viscous fluid of Beverly & Tanner
    (1992) to exp(-11): its core creeps, 11.1% faster than the Bingham plug. With the harmonic
    pair viscosity (the flume presets') the centre speed and the profile must follow it
    (docs/validation.md: +0.88%, L2 1.99% at t = 50 s; the centre at 35 s is 0.39% below that)."""
    summary, out = run_case("bingham-poiseuille", "output.vtk=false", "time.end=35",
                            "sph.viscous_operator=stress", "sph.pair_viscosity=harmonic",
                            "rheology.regularisation=1000", "rheology.max_viscosity=0.05")
    assert summary["status"] == "completed"
    z, u, case = load_profile(out)
    g = case["geometry"]
    G = case["fluid"]["rest_density"] * g["body_force"]
    mu, tau = case["fluid"]["viscosity"], case["rheology"]["yield_stress"]
    exact = biviscous_channel_velocity(z, g["half_width"], G, mu, tau, 0.05)
    assert abs(u.max() / exact.max() - 1.0) < 0.03
    assert relative_l2(u, exact) < 0.05
