# log E68: HM, students03 held out, seed 2 (log E67's HM fold recipe, seed changed)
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
  - {spec: ucy:zara01, weight: 1.0}
  - {spec: ucy:zara02, weight: 1.0}
  - {spec: biwi:runs/simdata/world/plaza_100, weight: 0.25}
  - {spec: biwi:runs/simdata/world/plaza_101, weight: 0.25}
  - {spec: biwi:runs/simdata/world/crossing_100, weight: 0.25}
  - {spec: biwi:runs/simdata/world/crossing_101, weight: 0.25}
  - {spec: biwi:runs/simdata/world/corridor_100, weight: 0.25}
  - {spec: biwi:runs/simdata/world/corridor_101, weight: 0.25}
  - {spec: biwi:runs/simdata/world/campus_100, weight: 0.25}
  - {spec: biwi:runs/simdata/world/campus_101, weight: 0.25}
  - {spec: biwi:runs/simdata/world/station_100, weight: 0.25}
  - {spec: biwi:runs/simdata/world/station_101, weight: 0.25}
  - {spec: biwi:runs/simdata/world/cafe_100, weight: 0.25}
  - {spec: biwi:runs/simdata/world/cafe_101, weight: 0.25}
  - {spec: biwi:runs/simdata/world/queue_100, weight: 0.25}
  - {spec: biwi:runs/simdata/world/queue_101, weight: 0.25}
  - {spec: biwi:runs/simdata/world/bottleneck_100, weight: 0.25}
  - {spec: biwi:runs/simdata/world/bottleneck_101, weight: 0.25}
  - {spec: jrdb:runs/simdata/campus, weight: 0.5}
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
  key_every: 3
  augment:
    crop: 24
    hide_members: 0.3
  prepare: benchmarks/make_training_data.sh runs/simdata 2 shipped
selection:
  k: best
inference:
  k: linkage
  symmetry: ground
  linkage_cut: 0.5
  pixel_linkage_cut: 0.45
  pixel_cut_per_halving: 0.1
  pixel_window_seconds: 2.1333333333333333
  fill_gaps: .inf
  panorama_lift: ground
seed: 2
