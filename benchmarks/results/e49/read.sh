#!/usr/bin/env bash
# E49's rule readings: the fixed camera stream (300 windows) and campus_val, every model.
cd /work/main
M="--model /work/main/groupdet/weights/pretrained.pt#fill_gaps=inf"
for X in P-s0 P-s1 PT-s0 PT-s1; do M="$M --model /work/runs/e49/$X/best.pt#fill_gaps=inf"; done
python -m benchmarks.faulted_validation $M --data 'sim:shipped,families?view=camera&windows=300&workers=2' \
  --data jrdb:runs/simdata/campus_val --json /work/runs/e49/faulted.json > /work/runs/e49/faulted.txt 2>&1
echo READ_DONE
