# Navigation, the learning scenario (examples/ppo_groupnav.py): a small courtyard with one
# standing conversational group in the middle and a few people, alone or in pairs, walking
# across it north-south between the robot's start and goal; short start-goal distances and
# a short time limit, so that an RL policy meets the goal, a group and passers-by many times
# in a few minutes of CPU training. Nobody enters next to the start: a robot that stays
# put is not run into.
name: nav-courtyard
description: The robot crosses a small courtyard past one standing group of three while a few people walk across.
duration: 30
seed: 15
fps: 10
world:
  bounds: [0, 0, 10, 8]
  walls:
    - [[0, 0], [0, 8]]
    - [[10, 0], [10, 8]]
sinks:
  south: [3, 0, 7, 0.4]
  north: [3, 7.6, 7, 8]
sources:
  - {name: south, area: [3.5, 0.5, 6.5, 1.1], rate: 0.05, initial: 1, route: [north], group_sizes: {1: 0.5, 2: 0.5}}
  - {name: north, area: [3.5, 6.9, 6.5, 7.5], rate: 0.05, initial: 1, route: [south], group_sizes: {1: 0.5, 2: 0.5}}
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
