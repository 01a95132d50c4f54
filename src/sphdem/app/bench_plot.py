"""The benchmark suite's results as one JSON file and a plot of the cost against N."""
import json
from pathlib import Path

#: the series of the scaling plot: (label, suite, dimension, label prefix)
SERIES = [("fluid 2D (dam break)", "sph", 2, "dam-break-2d-"),
          ("fluid 3D (block)", "sph", 3, "block-3d-"),
          ("grains 2D (settled bed)", "dem", 2, "bed-2d-"),
          ("grains 3D (settled bed)", "dem", 3, "bed-3d-")]


def cost_per_particle_step(result: dict) -> float:
    """Wall seconds per particle (or grain) per step, in ns."""
    return 1e9 * result["wall"] / (result["n"] * result["steps"])


def scaling_series(results: list) -> dict:
    """{series label: [(N, ns per particle-step), ...]} sorted by N; the reference cases (a fixed
    size at other settings) are left out."""
    out = {}
    for label, suite, dim, prefix in SERIES:
        points = sorted((r["n"], cost_per_particle_step(r)) for r in results
                        if r["suite"] == suite and r.get("dim") == dim
                        and r["label"].startswith(prefix) and "reference" not in r["label"])
        if points:
            out[label] = points
    return out


def linearity(points: list) -> float:
    """Largest over smallest cost per particle-step of a series (1 = exactly linear in N)."""
    costs = [c for _, c in points]
    return max(costs) / min(costs)


def write_results(results: list, path: Path) -> None:
    Path(path).write_text(json.dumps(results, indent=1))


def merged_results(results: list, path: Path) -> list:
    """The results saved at `path` with each (suite, label) measured again replaced by its new
    result (new cases added): one suite re-run keeps the others' figures."""
    path = Path(path)
    saved = json.loads(path.read_text()) if path.exists() else []
    fresh = {(r["suite"], r["label"]) for r in results}
    return [r for r in saved if (r["suite"], r["label"]) not in fresh] + list(results)


def plot_scaling(results: list, path: Path) -> Path:
    from .plotting import plt, save_figure  # matplotlib is loaded only for a figure

    fig, ax = plt.subplots(figsize=(6.4, 4.2))
    for label, points in scaling_series(results).items():
        n, cost = zip(*points)
        ax.plot(n, cost, "o-", label=f"{label}: max/min {linearity(points):.2f}")
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlabel("N (particles or grains)")
    ax.set_ylabel("wall time per particle-step (ns)")
    ax.set_title("sphdem bench: cost against N (2 threads)")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=8)
    return save_figure(fig, path)
