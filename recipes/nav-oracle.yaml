# A candidate for the shipped navigation policy: recipes/nav-shipped.yaml with the oracle as
# the residual's teacher. The oracle (simcrowd/nav/oracle.py: the sampling MPC planning on the
# simulator's own future states) drives 8 episodes per scene, then one DAgger round (the
# network drives, the oracle labels every step); the network, a residual on mpc, is fitted to
# the oracle's action less mpc's, then PPO as in the shipped recipe. Selection on the
# validation seeds 500000-500019 as there; nothing is chosen on the evaluation seeds.
# Rule, written before the run: it replaces the shipped policy if its selected checkpoint's
# mean validation success over the five scenes is above the shipped recipe's, 0.84 (both are
# the best of six checkpoints on the same 100 validation episodes).
#
#   nice -n 10 simcrowd nav-train --recipe recipes/nav-oracle.yaml --out runs/nav-oracle
nav:
  robot: holonomic
  observation: ground_truth
  reward: {progress: 0.1, collision: -5.0}
scenes: [campus, corridor, courtyard, crossing, plaza]
model: {d_model: 64, heads: 4, layers: 2, log_std_init: -2.0, residual: mpc}
bc:
  expert: oracle
  episodes: 8
  dagger_rounds: 1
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
