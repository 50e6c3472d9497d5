#!/usr/bin/env bash
# Regenerate the simulated training data of the detector (docs/training-data.md).
#
#   benchmarks/make_training_data.sh [OUT] [WORKERS] [WHAT]
#       (default OUT = runs/simdata, WORKERS = 2, WHAT = all; WHAT = shipped makes only what
#       recipes/shipped.yaml reads: OUT/world/* and OUT/campus, OUT/campus_val)
#
# OUT/windows_train/windows/world/SCENARIO_SEED.npz
#                           world windows (ETH/UCY protocol, meters, 2.5 Hz, 15-step windows,
#                           a key frame every 5 steps) of the 8 shipped scenarios x seeds
#                           100-139, each sequence a domain-randomised variation of its
#                           scenario (--randomize 1): --data windows:OUT/windows_train/windows/world
# OUT/windows_val/windows/world/
#                           the same for seeds 200-209 (validation, never trained on):
#                           --val windows:OUT/windows_val/windows/world
# OUT/windows_dr/windows/world/
#                           the same for seeds 110-117 (64 sequences, randomised): the
#                           randomised simulated crowds (log E10's dr rows; now a
#                           --sim spec: --sim windows:OUT/windows_dr/windows/world@0.1)
# OUT/world/SCENARIO_SEED/  ETH/UCY exports (obsmat.txt at 2.5 Hz + groups.txt), seeds
#                           100-102, unrandomised (the shipped model's recipe): --data biwi:DIR
# OUT/campus/               JRDB-Act layout, campus panorama with jrdb-like noise, seeds
#                           100-107 (training): --data jrdb:OUT/campus
# OUT/campus_val/           the same, seeds 108-109 (validation): --val jrdb:OUT/campus_val
# Seeds start at 100 so that nothing overlaps the demo (campus, seed 0) or the scenarios'
# own default seeds. Deterministic for any WORKERS: the same command writes the same files.
# A rerun skips finished sequences (generate resumes; a run folder counts as finished once
# its run.json exists).
set -euo pipefail
OUT=${1:-runs/simdata}
WORKERS=${2:-2}
WHAT=${3:-all}
case "$WHAT" in
  all|shipped) ;;
  *) echo "make_training_data.sh: WHAT: expected all or shipped, got '$WHAT'" >&2; exit 2 ;;
esac
SCENARIOS="plaza crossing corridor campus station cafe queue bottleneck"
SEEDS="100 101 102"
TRAIN_SEEDS="100-139"
VAL_SEEDS="200-209"
DR_SEEDS="110-117"
CAMPUS_SEEDS="100-107"
CAMPUS_VAL_SEEDS="108-109"
if [ "$WHAT" = all ]; then
  # shellcheck disable=SC2086
  simcrowd generate $SCENARIOS --seeds "$TRAIN_SEEDS" --formats windows --windows world --randomize 1 \
    --out "$OUT/windows_train" --workers "$WORKERS" --no-progress
  # shellcheck disable=SC2086
  simcrowd generate $SCENARIOS --seeds "$VAL_SEEDS" --formats windows --windows world --randomize 1 \
    --out "$OUT/windows_val" --workers "$WORKERS" --no-progress
  # shellcheck disable=SC2086
  simcrowd generate $SCENARIOS --seeds "$DR_SEEDS" --formats windows --windows world --randomize 1 \
    --out "$OUT/windows_dr" --workers "$WORKERS" --no-progress
fi
mkdir -p "$OUT/world"
for scenario in $SCENARIOS; do
  for seed in $SEEDS; do
    dir="$OUT/world/${scenario}_${seed}"
    if [ -f "$dir/run.json" ]; then continue; fi
    simcrowd run "$scenario" --seed "$seed" --out "$dir" --no-progress
  done
done
simcrowd generate campus --seeds "$CAMPUS_SEEDS" --out "$OUT/campus" --noise jrdb-like --formats jrdb --workers "$WORKERS" --no-progress
simcrowd generate campus --seeds "$CAMPUS_VAL_SEEDS" --out "$OUT/campus_val" --noise jrdb-like --formats jrdb --workers "$WORKERS" --no-progress
