#!/usr/bin/env bash
# A/B of two source trees on one benchmark, alternating in one window (docs/performance.md):
#   git worktree add /tmp/old REV
#   bash benchmarks/source_ab.sh /tmp/old/src src "dem --only bed-3d-198k" [ROUNDS]
# Each round runs `sphdem bench ARGS` once from each tree (its own Numba cache; the first
# round of a fresh tree includes nothing of the compile: the benchmarks warm up first).
set -euo pipefail
old=$1
new=$2
args=$3
rounds=${4:-2}
for round in $(seq "$rounds"); do
  for tree in "$old" "$new"; do
    echo "== $tree (round $round)"
    # the command line moved to sphdem.app.cli in session 10; older trees have sphdem.cli
    PYTHONPATH="$tree" python -c "import sys, importlib, importlib.util as u; \
cli = importlib.import_module('sphdem.app.cli' if u.find_spec('sphdem.app') else 'sphdem.cli'); \
sys.exit(cli.main())" bench $args
  done
done
