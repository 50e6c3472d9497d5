# An experiment, not the shipped policy: the shipped recipe on perceived observations (the
# sensor model, the Kalman tracker and the pretrained grouper in every training, validation
# and evaluation episode). Written before the run: it reports whether PPO on perceived
# observations finds a correction of mpc that the validation seeds (500000-500019) see, i.e.
# whether a checkpoint other than bc.pt is selected; it is not a candidate for the shipped
# weights in this round (those are chosen with ground truth, recipes/nav-shipped.yaml).
#
#   nice -n 5 simcrowd nav-train --recipe recipes/nav-perceived.yaml --out runs/nav-perceived
nav:
  robot: holonomic
  observation: perceived
  reward: {progress: 0.1, collision: -5.0}
scenes: [campus, corridor, courtyard, crossing, plaza]
model: {d_model: 64, heads: 4, layers: 2, log_std_init: -2.0, residual: mpc}
bc:
  expert: mpc
  episodes: 8
  dagger_rounds: 0
  epochs: 10
  lr: 1.0e-3
  batch_size: 256
  value_weight: 0.5
ppo:
  timesteps: 153600
  iterations: 10
  n_envs: 10
  vec: dummy
  n_steps: 256
  batch_size: 256
  epochs: 4
  lr: 1.0e-4
  gamma: 0.99
  gae_lambda: 0.95
  clip_range: 0.2
  ent_coef: 0.0
eval: {episodes: 20, seed: 0}
validate: {episodes: 20, seed: 500000, every: 2}
seed: 0
