# Campus walkway seen from a moving robot (JRDB-like): a 6 m wide walkway between
# buildings, students in both directions, groups chatting by the lawn; the robot drives
# along the walkway and back.
name: campus
description: A robot drives along a campus walkway among students walking alone and in groups and groups chatting at its side (JRDB-like).
duration: 120
seed: 6
fps: 15
world:
  bounds: [0, 0, 50, 14]
  walls:
    - [[0, 0], [50, 0]]
    - [[0, 14], [50, 14]]
  obstacles:
    - [[12, 9], [18, 9], [18, 12.5], [12, 12.5]]     # lawn bed
    - [[32, 1.5], [38, 1.5], [38, 4], [32, 4]]       # bike racks
sinks:
  west: [0, 1, 1, 13]
  east: [49, 1, 50, 13]
sources:
  - {name: west, area: [1.2, 4.5, 3, 8.5], rate: 0.35, initial: 5, route: [east]}
  - {name: east, area: [47, 4.5, 48.8, 8.5], rate: 0.35, initial: 5, route: [west]}
formations:
  - {name: lawn_chat, center: [22, 11.5], size: 3, join_rate: 0.01, leave_rate: 0.003, exits: [east, west]}
  - {name: racks_chat, center: [28, 2.5], size: 2, join_rate: 0.01, leave_rate: 0.003, exits: [east]}
  - {name: door_chat, center: [42, 11.8], size: 4, leave_rate: 0.003, exits: [west]}
robot:
  path: [[4, 6.5], [46, 6.5], [4, 6.5]]
  speed: 0.8
  radius: 0.4
  loop: true
# What the robot sees: JRDB's stitched 360-degree panorama (3760 x 480) on the robot,
# people annotated to 25 m, and a detector and tracker about as good as those run on JRDB
# (misses under occlusion and at range, jitter, false alarms, id switches, broken tracks;
# docs/sensors.md). `--noise clean|harsh` on the command line replaces the preset.
sensor:
  camera: {type: panorama, mount_height: 1.1}
  visibility: {max_range: 25}
  noise: jrdb-like
