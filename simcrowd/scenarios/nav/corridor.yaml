# Navigation: walk a 5 m corridor against and with walking groups in both directions.
name: nav-corridor
description: The robot drives down a 5 m corridor with people and walking groups in both directions.
duration: 60
seed: 12
fps: 10
world:
  bounds: [0, 0, 24, 5]
  walls:
    - [[0, 0], [24, 0]]
    - [[0, 5], [24, 5]]
sinks:
  west: [0, 0.5, 0.8, 4.5]
  east: [23.2, 0.5, 24, 4.5]
sources:
  - {name: west, area: [1, 0.8, 2.5, 4.2], rate: 0.3, initial: 3, route: [east], group_sizes: {1: 0.4, 2: 0.4, 3: 0.2}}
  - {name: east, area: [21.5, 0.8, 23, 4.2], rate: 0.3, initial: 3, route: [west], group_sizes: {1: 0.4, 2: 0.4, 3: 0.2}}
sensor:
  camera: {type: panorama, mount_height: 1.1}
  visibility: {max_range: 15}
  noise: jrdb-like
nav:
  start: [3, 1, 4, 4]
  goal: [19.5, 1, 20.5, 4]
  min_distance: 15
  time_limit: 40
  robot_radius: 0.3
  v_max: 1.0
  w_max: 1.0
