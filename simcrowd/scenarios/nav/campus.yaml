# Navigation: a stretch of campus walkway (like scenarios/campus.yaml, shorter): students
# walk alone and in groups both ways, groups chat at the side, a lawn bed and bike racks.
name: nav-campus
description: The robot drives along a campus walkway among students walking and chatting in groups.
duration: 60
seed: 13
fps: 10
world:
  bounds: [0, 0, 26, 12]
  walls:
    - [[0, 0], [26, 0]]
    - [[0, 12], [26, 12]]
  obstacles:
    - [[8, 8.5], [12, 8.5], [12, 11], [8, 11]]      # lawn bed
    - [[16, 1], [19, 1], [19, 2.5], [16, 2.5]]      # bike racks
sinks:
  west: [0, 1, 0.8, 11]
  east: [25.2, 1, 26, 11]
sources:
  - {name: west, area: [1, 3.5, 2.5, 7.5], rate: 0.3, initial: 3, route: [east]}
  - {name: east, area: [23.5, 3.5, 25, 7.5], rate: 0.3, initial: 3, route: [west]}
formations:
  - {name: lawn_chat, center: [14, 9.5], size: 3}
  - {name: racks_chat, center: [13, 2.2], size: 2}
  - {name: door_chat, center: [21, 9.8], size: 4}
sensor:
  camera: {type: panorama, mount_height: 1.1}
  visibility: {max_range: 15}
  noise: jrdb-like
nav:
  start: [2, 4, 3.5, 8]
  goal: [22, 4, 23.5, 8]
  min_distance: 18
  time_limit: 45
  robot_radius: 0.3
  v_max: 1.0
  w_max: 1.0
