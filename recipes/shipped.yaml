# How groupdet/weights/pretrained.pt was made (docs/detector.md, "The shipped model"): the
# paper's model at a smaller size (width 32, 2 layers, 4 heads), its track distance weighted
# towards the key frame (half-life 3 window frames, so that a person who walks away reads as
# apart within the window), trained on the three bundled UCY scenes mixed with simulated
# crowds (16 ETH/UCY-format sequences at a quarter of their windows each, and the JRDB-like
# campus panorama at half), the epoch and k rule chosen on
# held-out simulated sequences (seed 102 of the 8 scenarios, two campus sequences), never on
# a UCY scene; read with average linkage and the ground-plane symmetry, each track's missed
# boxes between two sightings filled in first (fill_gaps, chosen on simulated validation
# streams; benchmarks/results/sim_to_real_log.md, E35), pixel (camera) windows grouped at
# the linkage cut 0.45 (chosen on the camera validation stream and campus_val, log E50) and
# 0.1 higher for each halving of a pixel window's history below the network's 2.13 s (16
# frames at 7.5 Hz; log E52-E53: the network joins more in short pixel windows); the shipped
# run had both set afterwards by groupdet tune, which changes no weight; 360-degree
# panorama windows are read on the ground plane (panorama_lift, log E58-E60: each person's
# height from the feet row, lifted to 0.6 m footprints every 0.4 s and read as the metric
# windows are; training and its selection read them as pixels, so the weights are those the
# recipe trains); windows given in meters (top views) are grouped by the network's affinity
# averaged with baseline:proximity's (top_view_blend 0.5, log E69-E70: chosen on the
# leave-one-scene-out folds and the simulated world streams; set by groupdet tune like the
# cuts, training and its selection read the network alone). Three networks are trained,
# seeds 0, 1 and 2 (members: 3), and the checkpoint averages their affinities, each network
# reading a metric window as its canonical image and that image's mirror across the motion
# axis (symmetry canonical2: six network passes against the eight of one network read with
# the ground symmetry; log E74-E76). The shipped file's first network is the earlier
# shipped run of seed 0, the two others were trained with --set members=1 --set seed=S and
# packed with it (groupdet.recipe.pack_members), the symmetry then set by groupdet tune.
# Pinhole camera windows that carry their intrinsics are read on the ground plane as the
# panoramas are (pinhole_lift, log E79: a fresh pinhole camera stream .608 against .403 in
# pixels), set by groupdet tune like the cuts.
# Keys left out take their defaults (the paper's; docs/recipes.md).
#
#   benchmarks/make_training_data.sh runs/simdata 2 shipped    # the simulated data
#   groupdet train --recipe recipes/shipped.yaml --out runs/shipped   # 3 networks, ~15 min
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
  - {spec: ucy:students03, weight: 1.0}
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
  prepare: benchmarks/make_training_data.sh runs/simdata 2 shipped
selection:
  k: best
inference:
  k: linkage
  symmetry: canonical2
  linkage_cut: 0.5
  pixel_linkage_cut: 0.45
  pixel_cut_per_halving: 0.1
  pixel_window_seconds: 2.1333333333333333
  fill_gaps: .inf
  panorama_lift: ground
  pinhole_lift: ground
  top_view_blend: 0.5
seed: 0
members: 3
