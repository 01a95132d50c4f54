"""`sphdem sweep`: a grid of three coarse wall-jet runs on a local Dask cluster; the table; a
second call skips the completed runs; a bad sweep is refused before any run starts."""
import csv
import json
import math

import numpy as np
import pytest

from sphdem.app.sweep import read_sweep, run_sweep, series_figures
from sphdem.case.flume_layout import FlumeLayout
from sphdem.case.schema import CaseError, load_case

SWEEP = """
[sweep]
name = "tiny"
case = "wall-jet"
set = ["case.preset=coarse", "time.end=0.02", "time.output_interval=0.01", "output.vtk=false"]
workers = 2

[grid]
"inflow.alpha_s0" = [0.0, 0.002, 0.004]
"""


def final_profile(run_dir):
    """The last profile of profiles.csv against the first, x from the bed's start."""
    data = np.loadtxt(run_dir / "profiles.csv", delimiter=",", skiprows=1)
    first, last = data[data[:, 0] == data[0, 0]], data[data[:, 0] == data[-1, 0]]
    start = FlumeLayout(load_case(str(run_dir / "case.toml"))).bed_start
    return last[:, 1] - start, last[:, 2] - first[:, 2]


def test_series_figures_read_d_over_l_at_the_nearest_output(tmp_path):
    path = tmp_path / "series.csv"
    path.write_text("time,depth_to_length,max_sediment_fraction\n"
                    "0.0,0.0,0.0\n0.5,0.1,0.2\n1.02,0.3,0.1\n1.5,0.2,0.05\n2.0,0.25,0.0\n")
    figures = series_figures(path)
    assert figures["D/L at 1 s"] == 0.3 and figures["D/L at 2 s"] == 0.25
    assert math.isnan(figures["D/L at 3 s"])
    assert figures["peak_alpha_s"] == 0.2


def test_a_sweep_of_three_runs_on_dask_and_its_resume(tmp_path, figures_seen):
    path = tmp_path / "tiny.toml"
    path.write_text(SWEEP)
    sweep = read_sweep(path)
    assert [r.values["inflow.alpha_s0"] for r in sweep.runs] == [0.0, 0.002, 0.004]
    rows = run_sweep(sweep, tmp_path / "out")
    assert [r["status"] for r in rows] == ["completed"] * 3
    assert not any(r["skipped"] for r in rows)
    with (tmp_path / "out" / "sweep.csv").open() as fh:
        table = list(csv.DictReader(fh))
    assert [float(r["alpha_s0"]) for r in table] == [0.0, 0.002, 0.004]
    # the table is the runs' own figures, run by run (a sweep that mixed up its runs fails)
    for row, run in zip(table, sweep.runs):
        summary = json.loads((tmp_path / "out" / run.name / "summary.json").read_text())
        assert float(row["scour_depth_peak"]) == pytest.approx(
            summary["wall_jet"]["scour_depth_peak"], rel=1e-9, abs=1e-12)
    assert "| run | alpha_s0 | mu0 |" in (tmp_path / "out" / "sweep.md").read_text()
    # the peak alpha_s is the series' own; D/L at 1 s does not exist in a 0.02 s run
    for row, run in zip(rows, sweep.runs):
        with (tmp_path / "out" / run.name / "series.csv").open() as fh:
            peak = max(float(r["max_sediment_fraction"]) for r in csv.DictReader(fh))
        assert row["peak_alpha_s"] == peak
        assert math.isnan(row["D/L at 1 s"])
    # the sensitivity: Eq. 38 against the first run's final profile, by hand
    base = final_profile(tmp_path / "out" / sweep.runs[0].name)
    assert rows[0]["sensitivity"] == 0.0
    for row, run in zip(rows[1:], sweep.runs[1:]):
        x, y = final_profile(tmp_path / "out" / run.name)
        by_hand = np.sqrt(((np.interp(base[0], x, y) - base[1]) ** 2).sum()
                          / (base[1] ** 2).sum())
        assert row["sensitivity"] == pytest.approx(by_hand, rel=1e-12)
    # the inflow layer is there: more grains with more sediment
    grains = [int(next(csv.DictReader((tmp_path / "out" / r.name / "series.csv").open()))
                  ["n_grains"]) for r in sweep.runs]
    assert grains[0] < grains[1] < grains[2]
    again = run_sweep(sweep, tmp_path / "out")
    assert all(r["skipped"] for r in again)
    # the figures plot the table's and the runs' own data
    from sphdem.app.sweep import final_bed, plot_sweep

    names = {f.name for f in plot_sweep(tmp_path / "out")}
    assert names == {"peak_scour_vs_alpha.png", "final_profiles.png"}
    profiles = figures_seen["final_profiles.png"][0]["lines"]
    assert [label.split(" ")[0] for label, _, _ in profiles] == [r.name for r in sweep.runs]
    for (_, x, z), run in zip(profiles, sweep.runs):
        x_run, z_run = final_bed(tmp_path / "out" / run.name)
        np.testing.assert_array_equal(x, x_run)
        np.testing.assert_allclose(z, 1e3 * z_run, rtol=1e-12)
    peaks = figures_seen["peak_scour_vs_alpha.png"][0]["lines"][0]
    np.testing.assert_array_equal(peaks[1], [0.0, 0.002, 0.004])
    np.testing.assert_allclose(peaks[2], [float(r["scour_depth_peak"]) for r in table])


def test_a_bad_run_is_refused_before_the_sweep_starts(tmp_path):
    path = tmp_path / "bad.toml"
    path.write_text(SWEEP.replace('"inflow.alpha_s0" = [0.0, 0.002, 0.004]',
                                  '"sph.dx" = [0.01, -1.0]'))
    with pytest.raises(CaseError, match="sph.dx"):
        read_sweep(path)
    path.write_text(SWEEP.replace('workers = 2', 'workers = 2\nbaseline = "case03"'))
    with pytest.raises(CaseError, match="sweep.baseline"):
        read_sweep(path)
    path.write_text("[sweep]\nname = 'x'\n")
    with pytest.raises(CaseError, match="sweep.case"):
        read_sweep(path)


@pytest.mark.parametrize("name", ["table2.toml", "table2-coarse.toml"])
def test_the_shipped_table2_sweeps_read(name):
    """cases 3-11 of the paper's Table 2, each a valid case, compared with case 3."""
    from pathlib import Path

    sweep = read_sweep(Path(__file__).parents[2] / "cases" / name)
    cases = [r.name for r in sweep.runs if not r.name.startswith("case03-seed")]
    assert cases == [f"case{k:02d}" for k in range(3, 12)]
    assert sweep.baseline == "case03"
    # the coarse sweep's noise floor: case 3 again on beds that differ only in grains.seed
    seeds = [r for r in sweep.runs if r.name.startswith("case03-seed")]
    assert len(seeds) == (2 if name == "table2-coarse.toml" else 0)
