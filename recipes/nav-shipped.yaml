# The shipped learned navigation policy (simcrowd/nav/weights/learned.pt):
#   nice -n 10 simcrowd nav-train --recipe recipes/nav-shipped.yaml --out runs/nav
# Residual policy learning on the sampling MPC: the network's action is added to mpc's, its
# action head starts at zero (so the untrained policy is mpc exactly); behaviour cloning from
# mpc's own episodes then only fits the critic, and PPO improves on mpc on the five shipped
# nav scenes, holonomic robot, ground-truth observations. Model selection on validation seeds
# 500000-500019 (the warm start and every second PPO iteration); evaluation on 50 episodes per
# scene, seeds 0-49, the seeds nav-eval uses by default (training seeds are all >= 1,000,000).
# The collision weight -5 was chosen over -1 on the validation seeds (docs/navigation-policies.md).
nav:
  robot: holonomic
  observation: ground_truth
  grouper: pretrained  # unused with ground-truth observations; as the shipped weights recorded it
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
eval: {episodes: 50, seed: 0}
validate: {episodes: 20, seed: 500000, every: 2}
seed: 0
