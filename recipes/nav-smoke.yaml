# A tiny navigation recipe for the tests: a few seconds end to end.
# simcrowd nav-train --recipe recipes/nav-smoke.yaml --out runs/nav-smoke
nav:
  robot: holonomic
  observation: ground_truth
  max_humans: 8
  max_groups: 4
  time_limit: 6
scenes: [courtyard]
model: {d_model: 16, heads: 2, layers: 1}
bc: {expert: mpc, episodes: 2, dagger_rounds: 1, epochs: 2, batch_size: 64}
ppo: {timesteps: 128, iterations: 2, n_envs: 2, n_steps: 32, batch_size: 32, epochs: 1}
eval: {episodes: 2}
seed: 0
