# The paper's settings (Jahangard, Hayat & Rezatofighi 2023; docs/detector.md): every key
# left out takes its default, and the defaults are the paper's (docs/recipes.md lists them):
# LSTM hidden 32, 5 graph transformer layers, 8 heads, width 104 (about 720K parameters),
# the released code's loss weights (BCE 0.1, eig 5e-4, count 5e-4), Adam with lr 1e-4 and
# reduce-on-plateau by 0.1 after 5 epochs, batch 16, 50 epochs, seed 0; the epoch and the
# k rule chosen on the validation split.
#
#   groupdet train --recipe recipes/paper.yaml --out runs/paper
#   groupdet train --recipe recipes/paper.yaml --set model.ablation=gat --out runs/paper_gat
data:
  # JRDB-Act (https://jrdb.erc.monash.edu/), its train and val splits.
  train:
  - {spec: "jrdb:data/jrdb:train", weight: 1.0}
  val:
  - "jrdb:data/jrdb:val"
  prepare: download JRDB-Act and unpack it (labels/ and the tracking files) into data/jrdb
