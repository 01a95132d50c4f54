"""sphdem against its peers in one window (issue 20, item 1): ratios, never figures from two days.

    python benchmarks/peers.py [--rounds 3] [--lammps-dir /tmp/lammps-bed] [--skip-sph]

Grains: LAMMPS (../shared/peers/lammps/bed_rate.sh: gran/hooke/history, 2 ranks, settled 3D bed
of 202,176 spheres) and `sphdem bench dem --only bed-3d-198k`, interleaved `rounds` times.
Fluid: the C++/OpenMP yardstick (../shared/peers/yardstick, N = 25,000) and `sphdem bench sph
--only dam-break-2d-reference-verlet`, interleaved; DualSPHysics' rate on this machine is
0.0233 M particle-steps/s per yardstick Mpair/s (the peers' README), so the ratio to
DualSPHysics is (sphdem M particle-steps/s) / (yardstick Mpairs/s) / 0.0233.

Prints every run and each ratio as median [min, max] over the rounds (ratio of round k's sphdem
figure to the mean of the peer's runs just before and after it). Run it with nothing else on the
machine: a parallel job halves a figure.
"""
import argparse
import re
import statistics
import subprocess
import sys
from pathlib import Path

HERE = Path(__file__).resolve().parent
PEERS = HERE.parent.parent / "shared" / "peers"
#: M particle-steps/s of DualSPHysics v5.0 per yardstick Mpair/s (../shared/peers/README.md)
DUALSPHYSICS_PER_YARDSTICK = 0.0233
YARDSTICK_N = 25_000


def run(command, pattern):
    """Runs `command` and returns the float of `pattern`'s first group in its output."""
    out = subprocess.run(command, capture_output=True, text=True, check=True).stdout
    match = re.search(pattern, out)
    if match is None:
        raise SystemExit(f"no '{pattern}' in the output of {' '.join(command)}:\n{out}")
    return float(match.group(1))


def interleave(peer, ours, rounds):
    """peer, ours, peer, ours, ..., peer: each of ours against the mean of its two neighbours."""
    peer_runs = [peer()]
    ours_runs = []
    for _ in range(rounds):
        ours_runs.append(ours())
        peer_runs.append(peer())
    ratios = [o / (0.5 * (peer_runs[k] + peer_runs[k + 1])) for k, o in enumerate(ours_runs)]
    return peer_runs, ours_runs, ratios


def spread(values):
    return f"{statistics.median(values):.3f} [{min(values):.3f}, {max(values):.3f}]"


def measure(label, unit, command, pattern):
    """A function that runs `command` once, prints its figure and returns it."""
    def once():
        rate = run(command, pattern)
        print(f"  {label:10s} {rate:.3f} {unit}", flush=True)
        return rate
    return once


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--rounds", type=int, default=3)
    parser.add_argument("--lammps-dir", default="/tmp/lammps-bed")
    parser.add_argument("--skip-dem", action="store_true")
    parser.add_argument("--skip-sph", action="store_true")
    args = parser.parse_args(argv)
    sphdem = ["sphdem"]
    if not args.skip_dem:
        lammps = measure("lammps", "M atom-steps/s",
                         ["bash", str(PEERS / "lammps" / "bed_rate.sh"), args.lammps_dir],
                         r"lammps: ([0-9.]+) M atom-steps/s")
        dem = measure("sphdem", "M grain-steps/s",
                      sphdem + ["bench", "dem", "--only", "bed-3d-198k"],
                      r"bed-3d-198k: ([0-9.]+) M grain-steps/s")
        print("grains: LAMMPS and sphdem on the 3D bed of about 200k spheres", flush=True)
        _, _, ratios = interleave(lammps, dem, args.rounds)
        print(f"sphdem / LAMMPS (3D bed): {spread(ratios)}", flush=True)
    if not args.skip_sph:
        yardstick = measure("yardstick", "Mpairs/s",
                            [sys.executable, str(PEERS / "yardstick" / "yardstick.py"),
                             str(YARDSTICK_N)], r"Mpairs_per_s=([0-9.]+)")
        sph = measure("sphdem", "M particle-steps/s",
                      sphdem + ["bench", "sph", "--only", "dam-break-2d-reference-verlet"],
                      r"dam-break-2d-reference-verlet: ([0-9.]+) M particle-steps/s")
        print("fluid: the yardstick and sphdem's DualSPHysics reference case (Verlet)", flush=True)
        _, sph_runs, ratios = interleave(yardstick, sph, args.rounds)
        to_dualsphysics = [r / DUALSPHYSICS_PER_YARDSTICK for r in ratios]
        print(f"sphdem / DualSPHysics (2D dam break, via the yardstick): {spread(to_dualsphysics)}",
              flush=True)
        print(f"sphdem's runs: largest / smallest - 1 = {max(sph_runs) / min(sph_runs) - 1:.1%}",
              flush=True)


if __name__ == "__main__":
    main()
