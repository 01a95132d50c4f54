"""Issue 18, bar 3 against the water's spacing: the closed-box suspension of
tests/verification/test_coupling.py (averaged model, Di Felice's drag, 0.3 mm grains, 2D), its
mean settling speed over 0.01-0.04 s against Richardson-Zaki u_t (1 - phi)^n (n from Re_t),
at each volume fraction and spacing given. A spacing whose interaction radius 2h (1 + skin)
does not fit three times into the 12 mm periodic width runs in the width given after it, and
every width holds a whole number of spacings (or the case is refused). About 20 s a run.

    python benchmarks/rz_spacing.py [--phi 0.1,0.2,0.3] [DX_MM[:WIDTH_MM] ...]
"""
import argparse
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "tests" / "verification"))

from sphdem.analysis.references import richardson_zaki_exponent  # noqa: E402
from test_coupling import (WATER, averaged_suspension_speed,  # noqa: E402
                           schiller_naumann_terminal_velocity)

DIAMETER, VISCOSITY, GRAIN_DENSITY = 0.3e-3, 1e-3, 2650.0
SPACINGS = ("0.8", "1.0", "1.2", "1.6:16", "2.0:20")  # whole spacings to the width


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("--phi", default="0.3")
    parser.add_argument("spacings", nargs="*", default=SPACINGS)
    args = parser.parse_args()
    u_t = schiller_naumann_terminal_velocity(DIAMETER, VISCOSITY, GRAIN_DENSITY)
    n = richardson_zaki_exponent(WATER * u_t * DIAMETER / VISCOSITY)
    for phi in (float(v) for v in args.phi.split(",")):
        reference = u_t * (1.0 - phi) ** n
        for spacing in args.spacings:
            dx_mm, _, width_mm = spacing.partition(":")
            width = float(width_mm or 12.0) * 1e-3
            start = time.perf_counter()
            speed = averaged_suspension_speed(phi, float(dx_mm) * 1e-3, width)
            print(f"phi {phi:g}, dx {dx_mm} mm (h = {1.2 * float(dx_mm) * 1e-3 / DIAMETER:.1f} "
                  f"d), width {1e3 * width:g} mm: {1e3 * speed:.3f} mm/s against Richardson-Zaki "
                  f"{1e3 * reference:.3f} (n = {n:.2f}): {100 * (speed / reference - 1):+.1f}% "
                  f"({time.perf_counter() - start:.0f} s)", flush=True)


if __name__ == "__main__":
    main()
