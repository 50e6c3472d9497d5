# A recipe small enough for a test of a few seconds, on simulated windows made on the fly
# (no files): a tiny network (width 8, one layer), two epochs of 24 new campus and plaza
# windows each (world view, meters, sensor faults drawn per window), validated on 8 fixed
# simulated windows. It checks the streaming pipeline, not the method.
#
#   groupdet train --recipe recipes/sim-smoke.yaml --out runs/sim-smoke
model:
  lstm_hidden: 8
  dim: 8
  layers: 1
  heads: 2
optim:
  epochs: 2
  lr: 3.0e-3
  batch_size: 8
data:
  train:
  - {spec: "sim:campus,plaza?windows=24&per_scene=4", weight: 1.0}
  val:
  - "sim:campus?windows=8&per_scene=4&noise=jrdb-like"
  prepare: null
