"""`sphdem sweep`: a grid of three coarse wall-jet runs on a local Dask cluster; the table; a
second call skips the completed runs; a bad sweep is refused before any run starts."""
import csv
import json

import pytest

from sphdem.case.schema import CaseError
from sphdem.app.sweep import read_sweep, run_sweep

SWEEP = """
[sweep]
name = "tiny"
case = "wall-jet"
set = ["case.preset=coarse", "time.end=0.02", "time.output_interval=0.01", "output.vtk=false"]
workers = 2

[grid]
"inflow.alpha_s0" = [0.0, 0.002, 0.004]
"""


def test_a_sweep_of_three_runs_on_dask_and_its_resume(tmp_path):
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
    # the inflow layer is there: more grains with more sediment
    grains = [int(next(csv.DictReader((tmp_path / "out" / r.name / "series.csv").open()))
                  ["n_grains"]) for r in sweep.runs]
    assert grains[0] < grains[1] < grains[2]
    again = run_sweep(sweep, tmp_path / "out")
    assert all(r["skipped"] for r in again)


def test_a_bad_run_is_refused_before_the_sweep_starts(tmp_path):
    path = tmp_path / "bad.toml"
    path.write_text(SWEEP.replace('"inflow.alpha_s0" = [0.0, 0.002, 0.004]',
                                  '"sph.dx" = [0.01, -1.0]'))
    with pytest.raises(CaseError, match="sph.dx"):
        read_sweep(path)
    path.write_text("[sweep]\nname = 'x'\n")
    with pytest.raises(CaseError, match="sweep.case"):
        read_sweep(path)
