#!/bin/sh
# The FetchPush λ grid of PIPER-CrossQ+HER: one run per λ, seed 42, 160k env
# steps, the `reduced` CrossQ preset (goal-error inputs), Gymnasium physics,
# no demonstrations, 100 evaluation episodes every 20k steps (the preset's).
# λ = 0 is the baseline itself (PIPER's λ = 0 adds exactly 0; test
# `learner/tests/physics.rs`), so its row reads the committed baseline run;
# λ = 0.005 (the default) is Table 3's PIPER-CrossQ FetchPush run of seed 42
# (`piper reproduce --table contact --budget cpu --algos crossq --variants
# piper --env-physics gymnasium --tasks FetchPush-v4 --seeds 42`), read to 160k.
#
# Usage: sh docs/results/lambda-grid-push/run.sh PIPER_BINARY RUNS_DIR [λ ...]
# Each λ is a normal run directory RUNS_DIR/lam-<λ>-42: a finished one is
# skipped, an interrupted one resumed (SIGTERM leaves a checkpoint). Copy each
# finished run's metrics.csv here as lam-<λ>-42.metrics.csv, then
# `python3 docs/results/lambda-grid-push/table.py`.
set -e
bin=$1
runs=$2
shift 2
[ $# -gt 0 ] || set -- 0.1 0.001 0.05 0.01
for lam in "$@"; do
    dir=$runs/lam-$lam-42
    if [ -f "$dir/summary.json" ] && ! grep -q '"interrupted"' "$dir/summary.json"; then
        echo "lam $lam: finished"
        continue
    fi
    if [ -d "$dir/checkpoint" ]; then
        "$bin" train --inproc --out "$dir" --resume
    else
        "$bin" train --inproc --task FetchPush-v4 --algo crossq --preset reduced \
            --seed 42 --steps 160000 --lambda-phys "$lam" --out "$dir"
    fi
    # A run stopped by a signal exits cleanly with a checkpoint: stop the
    # grid there too, rather than starting the next λ.
    if grep -q '"interrupted"' "$dir/summary.json"; then
        echo "lam $lam: interrupted; rerun this script to resume it"
        exit 1
    fi
done
