data:
  augment:
    crop: 24
    dropout: 0.1
    flip: 0.5
    jitter: 0.03
    rotate: 1.0
    shift: 1.0
    truncate: 0.1
  key_every: 3
  prepare: benchmarks/make_training_data.sh runs/simdata 2 shipped
  train:
  - spec: ucy:zara01
    weight: 1.0
  - spec: ucy:zara02
    weight: 1.0
  - spec: biwi:runs/simdata/world/plaza_100
    weight: 0.25
  - spec: biwi:runs/simdata/world/plaza_101
    weight: 0.25
  - spec: biwi:runs/simdata/world/crossing_100
    weight: 0.25
  - spec: biwi:runs/simdata/world/crossing_101
    weight: 0.25
  - spec: biwi:runs/simdata/world/corridor_100
    weight: 0.25
  - spec: biwi:runs/simdata/world/corridor_101
    weight: 0.25
  - spec: biwi:runs/simdata/world/campus_100
    weight: 0.25
  - spec: biwi:runs/simdata/world/campus_101
    weight: 0.25
  - spec: biwi:runs/simdata/world/station_100
    weight: 0.25
  - spec: biwi:runs/simdata/world/station_101
    weight: 0.25
  - spec: biwi:runs/simdata/world/cafe_100
    weight: 0.25
  - spec: biwi:runs/simdata/world/cafe_101
    weight: 0.25
  - spec: biwi:runs/simdata/world/queue_100
    weight: 0.25
  - spec: biwi:runs/simdata/world/queue_101
    weight: 0.25
  - spec: biwi:runs/simdata/world/bottleneck_100
    weight: 0.25
  - spec: biwi:runs/simdata/world/bottleneck_101
    weight: 0.25
  - spec: jrdb:runs/simdata/campus
    weight: 0.5
  val:
  - biwi:runs/simdata/world/plaza_102
  - biwi:runs/simdata/world/crossing_102
  - biwi:runs/simdata/world/corridor_102
  - biwi:runs/simdata/world/campus_102
  - biwi:runs/simdata/world/station_102
  - biwi:runs/simdata/world/cafe_102
  - biwi:runs/simdata/world/queue_102
  - biwi:runs/simdata/world/bottleneck_102
  - jrdb:runs/simdata/campus_val
inference:
  k: linkage
  linkage_cut: 0.5
  score: product
  symmetry: ground
  fill_gaps: .inf
loss:
  alpha: 1.0
  bce: 1.0
  beta: 1.0
  count: 0.01
  eig: 0.01
  per_window: true
model:
  ablation: none
  affinity_hidden: 16
  count_hidden: 16
  dim: 32
  dropout: 0.0
  ffn_mult: 2
  gat: false
  heads: 4
  layers: 2
  lstm_hidden: 32
  meter_scale: 5.0
  no_euclidean: false
  no_motion: false
  no_residual: false
  recency_halflife: 3.0
optim:
  affinity_prior: 0.05
  batch_size: 8
  epochs: 25
  grad_clip: 5.0
  lr: 0.005
  lr_factor: 0.1
  lr_patience: 5
  threads: 1
seed: 1
selection:
  k: best
