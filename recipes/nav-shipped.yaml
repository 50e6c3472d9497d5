# The shipped learned navigation policy (simcrowd/nav/weights/learned.pt):
#   simcrowd nav-train --recipe recipes/nav-shipped.yaml --out runs/nav
# Behaviour cloning from the sampling MPC (its episodes, then DAgger rounds in which the
# network drives and the MPC labels), then PPO on the five shipped nav scenes, holonomic
# robot, ground-truth observations. Evaluation: 50 episodes per scene on seeds 0-49, the
# seeds nav-eval uses by default (training seeds are all >= 1,000,000).
nav:
  robot: holonomic
  observation: ground_truth
  reward: {progress: 1.0}
scenes: [campus, corridor, courtyard, crossing, plaza]
model: {d_model: 64, heads: 4, layers: 2, log_std_init: -1.5}
bc:
  expert: mpc
  episodes: 20
  dagger_rounds: 2
  epochs: 15
  lr: 1.0e-3
  batch_size: 256
  value_weight: 0.5
ppo:
  timesteps: 240000
  iterations: 12
  n_envs: 8
  vec: dummy
  n_steps: 256
  batch_size: 256
  epochs: 4
  lr: 1.0e-4
  gamma: 0.99
  gae_lambda: 0.95
  clip_range: 0.2
  ent_coef: 0.0
eval: {episodes: 50, seed: 0}
seed: 0
