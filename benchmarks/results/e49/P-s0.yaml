# E49 (P, seed 0): a network for pixel windows (benchmarks/results/sim_to_real_log.md).
model:
  dim: 32
  layers: 2
  heads: 4
  recency_halflife: 3.0
loss:
  bce: 1.0
  eig: 0.01
  count: 0.01
  per_window: true
optim:
  epochs: 25
  lr: 5.0e-3
  batch_size: 8
  affinity_prior: 0.05
data:
  train:
  - {spec: "sim:shipped,families?view=camera&windows=1200&workers=2", weight: 1.0}
  - {spec: jrdb:runs/simdata/campus, weight: 0.5}
  val:
  - "sim:shipped,families?view=camera&windows=400&workers=2"
  - jrdb:runs/simdata/campus_val
  key_every: 3
  augment:
    crop: 24
  prepare: benchmarks/make_training_data.sh runs/simdata 2 shipped
selection:
  k: best
inference:
  k: linkage
  symmetry: none
  linkage_cut: 0.5
  fill_gaps: .inf
seed: 0
