"""Poiseuille and Bingham plug flow in the periodic channel against the analytic profiles."""
import numpy as np
import pytest
import tomllib

from sphdem.analysis.references import bingham_channel_velocity, poiseuille_velocity, relative_l2


def load_profile(out):
    z, u = np.loadtxt(out / "profile.csv", delimiter=",", skiprows=1).T
    case = tomllib.loads((out / "case.toml").read_text())
    return z, u, case


def test_poiseuille_steady_profile(run_case):
    summary, out = run_case("poiseuille", "output.vtk=false")
    assert summary["status"] == "completed"
    z, u, case = load_profile(out)
    g = case["geometry"]
    nu = case["fluid"]["viscosity"] / case["fluid"]["rest_density"]
    exact = poiseuille_velocity(z, g["half_width"], g["body_force"], nu)
    assert relative_l2(u, exact) < 0.02


@pytest.mark.slow
def test_bingham_plug(run_case):
    summary, out = run_case("bingham-poiseuille", "output.vtk=false")
    assert summary["status"] == "completed"
    z, u, case = load_profile(out)
    g = case["geometry"]
    G = case["fluid"]["rest_density"] * g["body_force"]
    mu = case["fluid"]["viscosity"]
    tau = case["rheology"]["yield_stress"]
    d = g["half_width"]
    y0 = tau / G
    exact_plug = G * (d - y0) ** 2 / (2 * mu)
    plug = np.abs(z) < 0.5 * y0
    assert abs(u[plug].mean() - exact_plug) / exact_plug < 0.05
    # plug half-width: zero of the straight line fitted to du/dz in the sheared zone
    order = np.argsort(z)
    z, u = z[order], u[order]
    zc = 0.5 * (z[1:] + z[:-1])
    slope = np.abs(np.diff(u) / np.diff(z))
    sheared = (np.abs(zc) > y0 + 0.15 * (d - y0)) & (np.abs(zc) < d - 0.15 * (d - y0))
    k, c = np.polyfit(np.abs(zc[sheared]), slope[sheared], 1)
    y0_measured = -c / k
    assert abs(y0_measured - y0) / y0 < 0.05, (y0_measured, y0)
    exact = bingham_channel_velocity(z, d, G, mu, tau)
    assert relative_l2(u, exact) < 0.05
