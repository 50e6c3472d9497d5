# A recipe small enough for a test of a few seconds: a tiny network (width 8, one layer),
# two epochs on a few windows of a bundled UCY scene (a key frame every 40 annotation
# steps), validated on another. It checks the pipeline, not the method.
#
#   groupdet train --recipe recipes/smoke.yaml --out runs/smoke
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
  - {spec: ucy:zara01, weight: 1.0}
  val:
  - ucy:zara02
  key_every: 40
