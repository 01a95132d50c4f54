#!/usr/bin/env bash
# Re-runs the fluid verification cases at the settings of the tests and copies the report
# figures into docs/img. Usage: bash benchmarks/validation_runs.sh [OUTDIR]
set -euo pipefail
out=${1:-runs/validation}
mkdir -p "$out" docs/img
sphdem run hydrostatic --out "$out/hydrostatic" --overwrite --quiet
sphdem run dam-break --out "$out/dam-break" --overwrite --quiet --set time.end=0.7 --set time.output_interval=0.01
sphdem run poiseuille --out "$out/poiseuille" --overwrite --quiet
sphdem run bingham-poiseuille --out "$out/bingham" --overwrite --quiet --set sph.viscous_operator=stress
sphdem run couette --out "$out/couette" --overwrite --quiet
sphdem run bingham-poiseuille --out "$out/biviscous" --overwrite --quiet --set rheology.max_viscosity=0.05 \
  --set rheology.regularisation=1000 --set sph.viscous_operator=stress --set sph.pair_viscosity=harmonic
for c in hydrostatic dam-break poiseuille bingham couette biviscous; do
  sphdem report "$out/$c" > /dev/null
  for f in "$out/$c"/report/*.png; do cp "$f" "docs/img/${c}_$(basename "$f")"; done
done
