# Navigation, the learning scenario: a small courtyard with one standing conversational
# group in the middle and a few passers-by, short start-goal distances and a short time
# limit, so that an RL policy (examples/ppo_groupnav.py) meets the goal, a group and people
# within a few minutes of CPU training.
name: nav-courtyard
description: The robot crosses a small courtyard past one standing group of three and a few passers-by.
duration: 30
seed: 15
fps: 10
world:
  bounds: [0, 0, 10, 8]
  walls:
    - [[0, 0], [10, 0]]
    - [[0, 8], [10, 8]]
sinks:
  west: [0, 0.5, 0.6, 7.5]
  east: [9.4, 0.5, 10, 7.5]
sources:
  - {name: west, area: [0.8, 1, 1.6, 7], rate: 0.08, initial: 1, route: [east], group_sizes: {1: 0.5, 2: 0.5}}
  - {name: east, area: [8.4, 1, 9.2, 7], rate: 0.08, initial: 1, route: [west], group_sizes: {1: 0.5, 2: 0.5}}
formations:
  - {name: centre, center: [5, 4], size: 3}
sensor:
  camera: {type: panorama, mount_height: 1.1}
  visibility: {max_range: 15}
  noise: jrdb-like
nav:
  start: [1, 1.5, 2.5, 6.5]
  goal: [7.5, 1.5, 9, 6.5]
  min_distance: 5.5
  time_limit: 20
  robot_radius: 0.3
  v_max: 1.0
  w_max: 1.0
