# Navigation: cross a plaza where groups stand and chat (F-formations) and a few people
# walk through. The robot starts at the west edge and must reach the east edge.
name: nav-plaza
description: The robot crosses a plaza with five standing conversational groups and some passers-by.
duration: 60
seed: 11
fps: 10
world:
  bounds: [0, 0, 20, 14]
  walls:
    - [[0, 0], [20, 0]]
    - [[0, 14], [20, 14]]
sinks:
  west: [0, 1, 0.8, 13]
  east: [19.2, 1, 20, 13]
sources:
  - {name: west, area: [1, 1.5, 2, 12.5], rate: 0.15, initial: 2, route: [east], group_sizes: {1: 0.6, 2: 0.4}}
  - {name: east, area: [18, 1.5, 19, 12.5], rate: 0.15, initial: 2, route: [west], group_sizes: {1: 0.6, 2: 0.4}}
formations:
  - {name: north, center: [7.5, 9.5], size: 3}
  - {name: centre, center: [10, 6.5], size: 4}
  - {name: south, center: [7, 3.5], size: 2}
  - {name: east_chat, center: [13.5, 9], size: 3}
  - {name: east_pair, center: [13, 4], size: 2}
sensor:
  camera: {type: panorama, mount_height: 1.1}
  visibility: {max_range: 15}
  noise: jrdb-like
nav:
  start: [1.5, 2, 3, 12]
  goal: [17, 2, 18.5, 12]
  min_distance: 12
  time_limit: 40
  robot_radius: 0.3
  v_max: 1.0
  w_max: 1.0
