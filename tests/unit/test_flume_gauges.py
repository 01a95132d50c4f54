"""The flume gauges on synthetic beds whose answer is known by construction."""
import math
import numpy as np
import pytest

from sphdem.analysis.flume_gauges import (bed_profile, centreline_columns, level_at,
                                          quadratic_fit, scour_hole, truncate_profiles)


def test_bed_profile_is_the_highest_touching_grain_top_per_bin():
    edges = np.array([0.0, 1.0, 2.0, 3.0])
    pos = np.array([[0.5, 0, 0.2], [0.6, 0, 0.4], [1.5, 0, 0.1], [1.5, 0, 0.9], [2.9, 0, 5.0]])
    radius = np.full(5, 0.05)
    touching = np.array([True, True, True, False, False])  # the last two are in suspension
    z = bed_profile(pos, radius, touching, edges, floor_z=-1.0)
    np.testing.assert_allclose(z, [0.45, 0.15, -1.0])


def test_bed_profile_3d_averages_the_columns_across_the_flume():
    edges = np.array([0.0, 1.0])
    y_edges = np.array([0.0, 0.5, 1.0])
    pos = np.array([[0.5, 0.2, 0.3], [0.5, 0.7, 0.5]])
    z = bed_profile(pos, np.zeros(2), np.ones(2, bool), edges, 0.0, y_edges)
    np.testing.assert_allclose(z, [0.4])


@pytest.mark.parametrize("count, columns", [(1, [0]), (2, [0, 1]), (5, [2]), (6, [2, 3])])
def test_centreline_columns_are_the_middle_bins(count, columns):
    assert centreline_columns(count).tolist() == columns


def test_bed_profile_3d_on_the_centreline_reads_only_its_columns():
    # five y bins: a scour hole in the middle bin, the bed held up beside the side walls
    edges = np.array([0.0, 1.0])
    y_edges = np.linspace(0.0, 1.0, 6)
    tops = np.array([0.9, 0.8, 0.2, 0.8, 0.9])
    pos = np.column_stack([np.full(5, 0.5), 0.5 * (y_edges[1:] + y_edges[:-1]), tops])
    args = (pos, np.zeros(5), np.ones(5, bool), edges, 0.0, y_edges)
    np.testing.assert_allclose(bed_profile(*args, centreline_columns(5)), [0.2])
    np.testing.assert_allclose(bed_profile(*args), [tops.mean()])


def test_scour_hole_depth_length_and_position():
    centres = np.arange(10) * 0.01 + 0.005
    depth = np.array([0, 0.001, 0.004, 0.008, 0.012, 0.006, 0.003, 0.0005, 0.004, 0])
    d, length, x = scour_hole(depth, centres, threshold=0.002)
    assert d == pytest.approx(0.012)
    assert x == pytest.approx(centres[4])
    assert length == pytest.approx(5 * 0.01)  # bins 2..6; bin 8 is a separate dip


def test_scour_hole_of_an_untouched_bed_is_zero_long():
    d, length, x = scour_hole(np.full(5, 0.0001), np.arange(5.0), threshold=0.001)
    assert d == pytest.approx(0.0001) and length == 0.0 and np.isnan(x)


def test_quadratic_fit_recovers_a_parabola_exactly():
    t = np.linspace(0, 3, 20)
    fit = quadratic_fit(t, 2.0 * t**2 - 1.5 * t + 0.25)
    assert fit["a"] == pytest.approx(2.0) and fit["b"] == pytest.approx(-1.5)
    assert fit["c"] == pytest.approx(0.25) and fit["r2"] == pytest.approx(1.0)
    noisy = quadratic_fit(t, np.sin(5 * t))
    assert noisy["r2"] < 0.5


def test_level_at_a_station():
    pos = np.array([[0.9, 0, 0.1], [1.0, 0, 0.2], [1.3, 0, 0.9]])
    assert level_at(pos, 1.0, 0.15, 0.005) == pytest.approx(0.205)
    assert level_at(pos, 5.0, 0.15, 0.005) == 0.0


def test_profiles_after_the_restart_time_are_dropped(tmp_path):
    path = tmp_path / "profiles.csv"
    path.write_text("time,x,bed_z\n0,1,2\n0.5,1,2\n1.0,1,2\n")
    truncate_profiles(path, 0.5)
    assert path.read_text().splitlines() == ["time,x,bed_z", "0,1,2", "0.5,1,2"]


def test_running_median_drops_a_one_bin_gap_and_keeps_a_wide_hole():
    from sphdem.analysis.flume_gauges import running_median

    depth = np.zeros(20)
    depth[4] = 0.9e-3  # one grain missing from a bin: a one-bin spike
    depth[10:13] = 0.02  # a hole 3 bins wide
    smooth = running_median(depth, 5)
    assert smooth[4] == 0.0
    np.testing.assert_allclose(smooth[10:13], 0.02)
    assert smooth[9] == 0.0 and smooth[13] == 0.0
    np.testing.assert_array_equal(running_median(depth, 1), depth)
    # at the ends the window is cut short: the end bin is the median of itself and its 2 inner
    assert running_median(np.array([5.0, 1.0, 2.0, 9.0]), 5)[0] == 2.0


def test_scour_series_reads_the_gauges_again_from_profiles():
    from sphdem.analysis.flume_gauges import scour_series

    x = np.arange(20) * 0.002 + 0.501
    flat = np.zeros(20)
    later = flat.copy()
    later[5:9] = -0.01  # a hole 4 bins wide, 10 mm deep
    later[15] = -0.03  # and a one-bin spike
    profiles = {0.0: (x, flat), 0.5: (x, later)}
    raw = scour_series(profiles, 1, 0.001, bed_start=0.5)
    smooth = scour_series(profiles, 5, 0.001, bed_start=0.5)
    assert raw["scour_depth"][1] == pytest.approx(0.03)
    assert smooth["scour_depth"][1] == pytest.approx(0.01)
    assert smooth["scour_depth_raw"][1] == pytest.approx(0.03)
    assert smooth["hole_length"][1] == pytest.approx(4 * 0.002)
    assert smooth["scour_x"][1] == pytest.approx(x[5] - 0.5)
    assert smooth["scour_depth"][0] == 0.0 and list(smooth["time"]) == [0.0, 0.5]


def test_settling_time_is_where_a_decaying_signal_enters_its_band():
    """y = 1 + e^(-t/0.2) cos(20 t) settles within 10% of its late mean (1) once e^(-t/0.2) is
    below 0.1, i.e. before t = 0.2 ln 10 = 0.46 s and after its last excursion; a signal that
    keeps swinging has not settled; a run shorter than two windows gives None."""
    from sphdem.analysis.flume_gauges import settling_time

    t = np.linspace(0.0, 3.4, 69)
    settled = settling_time(t, 1.0 + np.exp(-t / 0.2) * np.cos(20 * t))
    assert 0.2 < settled <= 0.2 * math.log(10.0) + 0.05
    swinging = settling_time(t, 1.0 + 0.5 * np.sin(10 * t))
    assert swinging is None or swinging > t[-1] - 0.2
    assert settling_time(t[:20], np.ones(20)) is None
    assert settling_time(t, np.ones_like(t)) == 0.0


def test_eq38_error_norm_on_a_hand_computed_case():
    """Eq. 38, eps_Y = sqrt(sum dY_i^2 / sum Y_i^2), by hand: measured Y = (-0.01, -0.02,
    -0.01) at x = (0.1, 0.2, 0.3); the model's profile, sampled at x = 0, 0.2, 0.4 as (0,
    -0.018, 0), interpolates to (-0.009, -0.018, -0.009) there, so dY = (0.001, 0.002, 0.001),
    sum dY^2 = 6e-6, sum Y^2 = 6e-4 and eps_Y = sqrt(0.01) = 0.1 exactly."""
    from sphdem.analysis.flume_gauges import relative_error_norm

    x = [0.1, 0.2, 0.3]
    measured = [-0.01, -0.02, -0.01]
    assert relative_error_norm(x, measured, [0.0, 0.2, 0.4], [0.0, -0.018, 0.0]) == \
        pytest.approx(0.1, rel=1e-12)
    # the same profile as the measurement: no error; its mirror image (-Y): eps = 2
    assert relative_error_norm(x, measured, x, measured) == 0.0
    assert relative_error_norm(x, measured, x, [0.01, 0.02, 0.01]) == pytest.approx(2.0,
                                                                                     rel=1e-12)
