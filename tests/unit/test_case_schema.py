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
    from sphdem.dem.laws import critical_time_step
    from sphdem.state import sphere_mass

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


@pytest.mark.parametrize("name,key,length,fits", [
    ("hindered-settling", "box_width", 0.012, "0.0117 or 0.0126"),
    ("seepage", "column_width", 0.0103, "0.0099 or 0.0108"),
    ("poiseuille", "length", 0.012, "0.0117 or 0.0126")])
def test_periodic_length_off_the_water_lattice_is_refused(name, key, length, fits):
    """12 mm at dx = 0.9 mm is 13.33 spacings: the lattice would leave a seam (the packed bed's
    Ergun figure moved by 4% with one); the error names the key and the lengths that fit."""
    with pytest.raises(CaseError, match=rf"geometry.{key} = {length} is periodic and holds "
                                        rf".* use geometry.{key} = {fits} m"):
        load_case(name, [f"geometry.{key}={length}", "sph.dx=0.0009"])
    load_case(name, [f"geometry.{key}={13 * 0.0009}", "sph.dx=0.0009"])  # 13 spacings


def test_a_seepage_drive_that_cancels_gravity_is_refused():
    """geometry.body_force may slow the seepage (b < 0, bar 1's Re 0.1) but not undo it."""
    with pytest.raises(CaseError, match=r"geometry.body_force = -9.81 cancels gravity"):
        load_case("seepage", ["geometry.body_force=-9.81"])
    load_case("seepage", ["geometry.body_force=-6.7"])


@pytest.mark.parametrize("override,suggested", [
    (["sph.dxx=0.01"], "'sph.dx'"),
    (["geometry.tank_widht=0.3"], "'geometry.tank_width'"),
    (["sphh.dx=0.01"], "'sph'"),
    (["coupling.dragg=true"], "'coupling.drag'"),
])
def test_a_misspelt_key_gets_did_you_mean_and_the_keys_command(override, suggested):
    with pytest.raises(CaseError) as err:
        load_case("settling-grain" if override[0].startswith("coupling") else "hydrostatic",
                  override)
    text = str(err.value)
    assert f"did you mean {suggested}" in text, text
    section = override[0].split(".")[0]
    assert (f"`sphdem keys {section}`" in text) or ("`sphdem keys`" in text), text


def test_a_key_unlike_any_other_gets_no_suggestion():
    with pytest.raises(CaseError) as err:
        load_case("hydrostatic", ["sph.zzzqqq=1"])
    assert "did you mean" not in str(err.value) and "`sphdem keys sph`" in str(err.value)


def test_keys_lists_every_key_with_its_default_unit_and_description():
    """`sphdem keys` walks the schema: every field of every section (each geometry kind too)
    appears once, with the field's own default, and every key has a description."""
    from sphdem.case.keys import key_rows
    from sphdem.case.schema import Case, SphSection

    rows = key_rows(Case)
    assert all(r.description for r in rows), [r.key for r in rows if not r.description]
    by_key = {r.key: r for r in rows}
    assert len(by_key) == len(rows)
    for name, field in SphSection.model_fields.items():
        row = by_key[f"sph.{name}"]
        assert row.default in (repr(field.default), str(field.default).lower(), str(field.default))
    assert by_key["sph.dx"].unit == "m"
    from sphdem.case.keys import section_variants

    for kind, variant in section_variants(Case, "geometry").items():
        for name in variant.model_fields:
            assert name == "kind" or f"geometry.{name} ({kind})" in by_key, (kind, name)
    with pytest.raises(KeyError, match="one of case, geometry"):
        key_rows(Case, "nosuch")


def test_keys_command_prints_a_section():
    import subprocess
    import sys

    done = subprocess.run([sys.executable, "-m", "sphdem.app.cli", "keys", "time"],
                          capture_output=True, text=True, check=True)
    assert "time.end" in done.stdout and "[s]" in done.stdout and "time.dx" not in done.stdout
    assert "sph.dx" not in done.stdout
    bad = subprocess.run([sys.executable, "-m", "sphdem.app.cli", "keys", "tyme"],
                         capture_output=True, text=True)
    assert bad.returncode == 2 and "unknown section 'tyme'" in bad.stderr
