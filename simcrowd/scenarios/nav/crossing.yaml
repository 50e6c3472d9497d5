# Navigation: cross a square diagonally while two flows of people and groups cross it.
name: nav-crossing
description: The robot crosses a square diagonally through two perpendicular flows of walkers and walking groups.
duration: 60
seed: 14
fps: 10
world:
  bounds: [0, 0, 16, 16]
sinks:
  east: [15.2, 4, 16, 12]
  north: [4, 15.2, 12, 16]
sources:
  - {name: west, area: [0.5, 5, 2, 11], rate: 0.35, initial: 3, route: [east]}
  - {name: south, area: [5, 0.5, 11, 2], rate: 0.35, initial: 3, route: [north]}
sensor:
  camera: {type: panorama, mount_height: 1.1}
  visibility: {max_range: 15}
  noise: jrdb-like
nav:
  start: [1, 13, 3, 15]
  goal: [13, 1, 15, 3]
  min_distance: 14
  time_limit: 40
  robot_radius: 0.3
  v_max: 1.0
  w_max: 1.0
