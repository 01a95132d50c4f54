"""The averaged coupling's cost against the paper's (issue 18, bar 9), in one process and one
window: two coarse wall jets, one per coupling.model, from their own checkpoints, stepped in
alternate blocks so that the machine's drift falls on both alike.

    sphdem run wall-jet --out /tmp/wj-paper --set case.preset=coarse \\
        --set coupling.model=paper --set time.end=0.4
    sphdem run wall-jet --out /tmp/wj-averaged --set case.preset=coarse \\
        --set coupling.model=averaged --set time.end=0.4
    python benchmarks/coupling_cost.py /tmp/wj-paper/checkpoints/checkpoint_N.h5 \\
        /tmp/wj-averaged/checkpoints/checkpoint_M.h5 [BLOCKS] [STEPS]

Per block of STEPS fluid steps it takes, for each model, ms per step of: the coupling phase
(fields, forces, reaction, alpha_s), the fluid's volume fraction (the averaged model's eps
pass, timed inside the fluid rates), the two together, and the whole step. It prints each
figure's median over the blocks, and the ratio averaged / paper of each block pair with its
median and [min, max]."""
import statistics
import sys
import time

from sphdem.app.bench_coupled import coupled_simulation

MODELS = ("paper", "averaged")
#: fluid steps before the timing starts (compilation, the first lists)
WARM_UP_STEPS = 5
FIGURES = ("coupling", "eps pass", "coupling + eps", "step")


def timed_porosity(sim) -> dict:
    """Wrap the simulation's eps pass so that its seconds add up in the returned dict."""
    spent = {"seconds": 0.0}
    update = sim.coupling.update_fluid_porosity

    def wrapper():
        start = time.perf_counter()
        update()
        spent["seconds"] += time.perf_counter() - start
    sim.coupling.update_fluid_porosity = wrapper
    return spent


def block(sim, porosity, steps) -> dict:
    """ms per step of FIGURES over `steps` fluid steps."""
    sim.timers.seconds.clear()
    porosity["seconds"] = 0.0
    start = time.perf_counter()
    for _ in range(steps):
        sim.advance()
    wall = time.perf_counter() - start
    coupling = sim.timers.seconds["coupling"]
    eps = porosity["seconds"]
    return {name: 1e3 * value / steps for name, value in
            zip(FIGURES, (coupling, eps, coupling + eps, wall))}


def main(paper_checkpoint, averaged_checkpoint, blocks=7, steps=100) -> None:
    sims = {"paper": coupled_simulation("wall-jet", [], paper_checkpoint),
            "averaged": coupled_simulation("wall-jet", [], averaged_checkpoint)}
    for model, sim in sims.items():
        if sim.case.coupling.model != model:
            raise SystemExit(f"{model}: the checkpoint holds coupling.model = "
                             f"{sim.case.coupling.model!r}")
    porosity = {model: timed_porosity(sim) for model, sim in sims.items()}
    for sim in sims.values():
        for _ in range(WARM_UP_STEPS):
            sim.advance()
    rows = {model: [] for model in MODELS}
    for _ in range(blocks):
        for model in MODELS:
            rows[model].append(block(sims[model], porosity[model], steps))
    for model in MODELS:
        sim = sims[model]
        print(f"{model:9s} ({len(sim.coupling.active)} grains in the coupling, "
              f"{sim.n_fluid} fluid particles, t = {sim.time:.3f} s): " + ", ".join(
                  f"{name} {statistics.median(r[name] for r in rows[model]):.3f}"
                  for name in FIGURES) + " ms per step (median of the blocks)")
    for name in FIGURES:
        if name == "eps pass":
            continue
        ratios = [a[name] / p[name] for a, p in zip(rows["averaged"], rows["paper"])]
        print(f"averaged / paper, {name:15s} {statistics.median(ratios):.2f} "
              f"[{min(ratios):.2f}, {max(ratios):.2f}] over {blocks} block pairs of {steps} steps")


if __name__ == "__main__":
    main(sys.argv[1], sys.argv[2], *(int(a) for a in sys.argv[3:5]))
