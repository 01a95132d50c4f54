"""Bad case input gives an error that names the key and what would fix it."""
import pytest

import sphdem
from sphdem.case.schema import CaseError, load_case


@pytest.mark.parametrize("override,key,hint", [
    (["sph.dxx=0.01"], "sph.dxx", "unknown key"),
    (["sph.dx=-0.01"], "sph.dx", "greater than 0"),
    (["sph.dx=0"], "sph.dx", "greater than 0"),
    (["sph.dx=\"big\""], "sph.dx", "number"),
    (["sph.h_factor=1.7"], "sph.h_factor", "(1, 1.5]"),
    (["sph.kernel=\"gauss\""], "sph.kernel", "cubic"),
    (["geometry.tank_height=0.1"], "geometry.tank_height", "does not contain its water"),
    (["sph.dx=1e-6"], "sph.dx", "larger sph.dx"),
    (["fluid.rest_density=nan"], "fluid.rest_density", "finite"),
    (["case.dim=4"], "case.dim", "2 or 3"),
    (["scour.bed_smoothing_bins=4"], "scour.bed_smoothing_bins", "use 3 or 5"),
])
def test_errors_name_the_key(override, key, hint):
    with pytest.raises(CaseError) as err:
        load_case("hydrostatic", override)
    text = str(err.value)
    assert key.split(".")[-1] in text and hint in text, text


def test_unknown_case_name_lists_builtins():
    with pytest.raises(CaseError, match="dam-break"):
        load_case("no-such-case")


def test_builtin_cases_validate():
    for name in sphdem.builtin_case_names():
        assert load_case(name).case.name == name


def test_grain_step_above_the_critical_step_is_refused():
    from sphdem.dem.laws import critical_time_step, sphere_mass

    critical = critical_time_step(sphere_mass(0.5 * 0.85e-3, 2650.0), 1000.0)
    sphdem.load_case("grain-impact", [f"dem.dt={0.9 * critical}"])
    with pytest.raises(sphdem.CaseError, match=r"dem\.dt.*critical step of Eq\. 35"):
        sphdem.load_case("grain-impact", [f"dem.dt={1.1 * critical}"])


def test_grain_region_too_small_names_the_key():
    with pytest.raises(sphdem.CaseError, match="grains.diameter"):
        sphdem.load_case("bed", ["geometry.bed_height=0.002"])


def test_coupled_h_below_two_d50_is_refused_with_a_value():
    with pytest.raises(CaseError, match=r"sph.dx = 0.001 .* below 2 x d50 .* use sph.dx >= "):
        load_case("settling-grain", ["sph.dx=0.001"])
    load_case("settling-grain", ["sph.dx=0.0014"])  # h = 1.82 mm >= 2 d50 = 1.7 mm


def test_short_periodic_box_is_refused_before_the_run():
    with pytest.raises(CaseError, match=r"geometry.box_width = 0.004 is periodic"):
        load_case("hindered-settling", ["geometry.box_width=0.004", "sph.dx=0.0006"])
