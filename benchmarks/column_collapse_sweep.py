"""Column collapse against Lube et al. (2005): runout ratio (L_inf - L0)/L0 for several aspect
ratios a = H0/L0. Writes docs/img/column_collapse.png and prints one line per run.

    python benchmarks/column_collapse_sweep.py [out_dir]
"""
import json
import sys
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

import sphdem  # noqa: E402
from sphdem.analysis.references import lube_runout_ratio  # noqa: E402

ASPECTS = (0.5, 1.0, 1.5, 2.0)
WIDTH = 0.05


def main(out_root: Path) -> None:
    results = []
    for a in ASPECTS:
        height = a * WIDTH
        case = sphdem.load_case("column-collapse", [
            f"geometry.column_height={height}", f"geometry.channel_length={WIDTH * (2 + 3 * a)}",
            "time.end=0.8", "output.progress=false", "output.vtk=false"])
        summary = sphdem.run_case(case, out_root / f"a{a}", overwrite=True)
        ratio = summary["final"]["runout_ratio"]
        results.append({"aspect": a, "runout_ratio": ratio, "lube": lube_runout_ratio(a),
                        "final_height_over_L0": summary["final"]["final_height"] / WIDTH,
                        "n_grains": summary["n_grains"], "wall_seconds": summary["wall_seconds"]})
        print(f"a = {a}: (L-L0)/L0 = {ratio:.3f}, Lube {lube_runout_ratio(a):.3f}, "
              f"error {ratio / lube_runout_ratio(a) - 1:+.1%}, {summary['n_grains']} grains, "
              f"{summary['wall_seconds']:.0f} s", flush=True)
    (out_root / "column_collapse.json").write_text(json.dumps(results, indent=2))
    a = np.array([r["aspect"] for r in results])
    fig, ax = plt.subplots(figsize=(5, 3.6))
    grid = np.linspace(0.3, 2.2, 50)
    ax.plot(grid, [lube_runout_ratio(x) for x in grid], "k-", label="Lube et al. (2005)")
    ax.fill_between(grid, [0.75 * lube_runout_ratio(x) for x in grid],
                    [1.25 * lube_runout_ratio(x) for x in grid], color="0.85", label="±25%")
    ax.plot(a, [r["runout_ratio"] for r in results], "o", label="sphdem (2D, mu_r = 0.3)")
    ax.set_xlabel("aspect ratio a = H0/L0")
    ax.set_ylabel("(L_inf - L0)/L0")
    ax.legend()
    fig.tight_layout()
    Path("docs/img").mkdir(parents=True, exist_ok=True)
    fig.savefig("docs/img/column_collapse.png", dpi=120)


if __name__ == "__main__":
    main(Path(sys.argv[1] if len(sys.argv) > 1 else "runs/column-collapse-sweep"))
