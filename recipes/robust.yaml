# A candidate for the next shipped model, not shipped: the shipped recipe's network and
# losses, trained on the three bundled UCY scenes mixed with simulated windows made on the fly
# (the eight shipped scenarios randomised and the situation families of
# simcrowd.datasets.families, in the world view in meters and the panorama view in pixels,
# with sensor faults drawn per window: misses, bursts, jitter, false positives, identity
# switches), new windows every epoch. The epoch and the k rule are chosen on fixed simulated
# validation windows (their own seed stream), never on a UCY scene, a check suite or a stress
# plan. Keys left out take their defaults (docs/recipes.md).
#
#   groupdet train --recipe recipes/robust.yaml --out runs/robust [--resume]
model:
  dim: 32
  layers: 2
  heads: 4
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
  - {spec: "sim:shipped,families?view=both&windows=1500&workers=2", weight: 1.0}
  val:
  - "sim:shipped,families?view=world&windows=300&workers=2"
  - "sim:shipped,families?view=camera&windows=300&workers=2"
  key_every: 3
  augment:
    crop: 24
  prepare: null
selection:
  k: best
inference:
  k: linkage
  symmetry: ground
seed: 0
