"""Still water in a tank: bottom pressure rho g H within 3% and max speed below 0.02 sqrt(gH)
after 1 s (issue 2)."""
import math

import pytest

from sphdem.io.series import read_series_columns


def check_still_tank(out, water_height, g=9.81, rho=1000.0):
    s = read_series_columns(out / "series.csv")
    assert s["time"][-1] >= 1.0
    p_ref = rho * g * water_height
    assert abs(s["p_bottom"][-1] - p_ref) / p_ref < 0.03, (s["p_bottom"][-1], p_ref)
    assert max(s["max_speed"]) < 0.02 * math.sqrt(g * water_height), max(s["max_speed"])
    return s


def test_hydrostatic_2d(run_case):
    summary, out = run_case("hydrostatic", "time.end=1.0")
    assert summary["status"] == "completed"
    check_still_tank(out, 0.3)


@pytest.mark.long  # over 2 min in a cold CI cache (session 15)
def test_hydrostatic_3d(run_case):
    summary, out = run_case("hydrostatic", "case.dim=3", "sph.h_factor=1.3",
                            "geometry.tank_width=0.1", "geometry.tank_depth=0.1",
                            "geometry.water_height=0.2", "time.end=1.0",
                            "time.output_interval=0.1", "output.vtk=false")
    assert summary["status"] == "completed"
    check_still_tank(out, 0.2)
