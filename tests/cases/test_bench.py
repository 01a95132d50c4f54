"""The benchmark suite's plumbing (benchmarks are not tests: the figures are in
docs/performance.md). A quick fluid case must report every phase of a step, and the scaling
summary must be computed from the results as documented."""
import json
import statistics

import pytest

from sphdem.app.bench import TIMED_BLOCKS, run_benchmarks
from sphdem.app.bench_plot import cost_per_particle_step, linearity, merged_results, plot_scaling, \
    scaling_series, write_results


def test_quick_fluid_benchmark_reports_every_phase(tmp_path):
    (result,) = run_benchmarks(quick=True, only="reference-verlet")
    assert result["rate"] > 0 and result["pair_rate"] > 0
    # the rate is the median of the timed blocks' rates; the mean is the steps over the wall time
    assert len(result["block_rates"]) == min(TIMED_BLOCKS, result["steps"])
    assert result["rate"] == pytest.approx(statistics.median(result["block_rates"]), rel=1e-12)
    mean = result["n"] * result["steps"] / result["wall"]
    assert result["mean_rate"] == pytest.approx(mean, rel=1e-12)
    assert {"neighbours", "fluid rates", "integration", "output (one)"} <= set(result["phases_ms"])
    # the phases of the timed steps cannot take longer than the steps themselves
    stepping = sum(v for k, v in result["phases_ms"].items() if k != "output (one)")
    assert stepping <= 1e3 * result["wall"] / result["steps"] * 1.001
    assert result["bytes_per_particle"] > 100  # at least the particle arrays
    write_results([result], tmp_path / "bench.json")
    assert json.loads((tmp_path / "bench.json").read_text())[0]["label"] == result["label"]


def test_scaling_summary():
    results = [{"suite": "dem", "dim": 2, "label": f"bed-2d-{n}", "n": n, "steps": 10,
                "wall": wall} for n, wall in ((1000, 1e-3), (4000, 5e-3), (16000, 16e-3))]
    results.append({"suite": "dem", "dim": 2, "label": "bed-2d-reference", "n": 10,
                    "steps": 1, "wall": 1.0})
    series = scaling_series(results)
    points = series["grains 2D (settled bed)"]
    assert [n for n, _ in points] == [1000, 4000, 16000]  # sorted, reference left out
    assert cost_per_particle_step(results[0]) == 100.0  # ns
    assert linearity(points) == 125.0 / 100.0


def test_scaling_plot_is_written(tmp_path):
    results = [{"suite": "sph", "dim": 2, "label": f"dam-break-2d-{n}", "n": n, "steps": 1,
                "wall": n * 1e-6} for n in (100, 1600)]
    assert plot_scaling(results, tmp_path / "scaling.png").stat().st_size > 1000


def test_a_suite_run_again_replaces_only_its_own_results(tmp_path):
    path = tmp_path / "bench.json"
    old = [{"suite": "sph", "label": "dam-break-2d-25k", "rate": 1.0},
           {"suite": "dem", "label": "bed-2d-50k", "rate": 2.0}]
    write_results(old, path)
    new = [{"suite": "dem", "label": "bed-2d-50k", "rate": 3.0},
           {"suite": "dem", "label": "bed-3d-11k", "rate": 4.0}]
    merged = merged_results(new, path)
    assert {(r["label"], r["rate"]) for r in merged} == {
        ("dam-break-2d-25k", 1.0), ("bed-2d-50k", 3.0), ("bed-3d-11k", 4.0)}
    assert merged_results(new, tmp_path / "absent.json") == new
