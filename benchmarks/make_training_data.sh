#!/usr/bin/env bash
# Regenerate the simulated training data of the shipped detector (docs/training-data.md).
#
#   benchmarks/make_training_data.sh [OUT]        (default OUT = runs/simdata)
#
# OUT/world/SCENARIO_SEED/  ETH/UCY exports (obsmat.txt at 2.5 Hz + groups.txt), one per
#                           shipped scenario and seed: --data biwi:OUT/world/SCENARIO_SEED
# OUT/campus/               JRDB-Act layout, campus panorama with jrdb-like noise, seeds
#                           100-107 (training): --data jrdb:OUT/campus
# OUT/campus_val/           the same, seeds 108-109 (validation): --val jrdb:OUT/campus_val
# World seeds 100 and 101 are for training, 102 for validation.
# Seeds start at 100 so that nothing overlaps the demo (campus, seed 0) or the scenarios'
# own default seeds. Deterministic: the same command writes the same files. A rerun skips
# finished runs (a run folder counts as finished once its run.json exists).
set -euo pipefail
OUT=${1:-runs/simdata}
SCENARIOS="plaza crossing corridor campus station cafe queue bottleneck"
SEEDS="100 101 102"
CAMPUS_SEEDS="100-107"
CAMPUS_VAL_SEEDS="108-109"
mkdir -p "$OUT/world"
for scenario in $SCENARIOS; do
  for seed in $SEEDS; do
    dir="$OUT/world/${scenario}_${seed}"
    if [ -f "$dir/run.json" ]; then continue; fi
    simcrowd run "$scenario" --seed "$seed" --out "$dir" --no-progress
  done
done
simcrowd generate campus --seeds "$CAMPUS_SEEDS" --out "$OUT/campus" --noise jrdb-like --formats jrdb --workers 1 --no-progress
simcrowd generate campus --seeds "$CAMPUS_VAL_SEEDS" --out "$OUT/campus_val" --noise jrdb-like --formats jrdb --workers 1 --no-progress
