# Navigation: CrowdNav's circle-crossing benchmark. Five people start on a 4 m circle (each in a
# 1 m square around its point) and walk at 1 m/s to the opposite point, where they leave; the
# people are the simulator's social-force walkers (CrowdNav's are ORCA), 0.3 m bodies as
# CrowdNav's. The robot does not exist for them (nav.robot_visible: false) and crosses the circle
# from (0, -4) to (0, 4) within 25 s.
name: circle-crossing
description: "CrowdNav's circle crossing: 5 people on a 4 m circle walk to the opposite point; the robot, invisible to them, crosses from (0, -4) to (0, 4)."
duration: 60
seed: 21
fps: 10
world:
  bounds: [-8, -8, 8, 8]
people:
  speed:  {mean: 1.0, std: 0.0, min: 1.0, max: 1.0}
  radius: {mean: 0.3, std: 0.0, min: 0.3, max: 0.3}
sinks:
  to0: [-3.74, -2.85, -2.74, -1.85]
  to1: [0.74, -4.30, 1.74, -3.30]
  to2: [3.50, -0.50, 4.50, 0.50]
  to3: [0.74, 3.30, 1.74, 4.30]
  to4: [-3.74, 1.85, -2.74, 2.85]
sources:
  - {name: p0, area: [2.74, 1.85, 3.74, 2.85], initial: 1, route: [to0], group_sizes: {1: 1}}
  - {name: p1, area: [-1.74, 3.30, -0.74, 4.30], initial: 1, route: [to1], group_sizes: {1: 1}}
  - {name: p2, area: [-4.50, -0.50, -3.50, 0.50], initial: 1, route: [to2], group_sizes: {1: 1}}
  - {name: p3, area: [-1.74, -4.30, -0.74, -3.30], initial: 1, route: [to3], group_sizes: {1: 1}}
  - {name: p4, area: [2.74, -2.85, 3.74, -1.85], initial: 1, route: [to4], group_sizes: {1: 1}}
sensor:
  camera: {type: panorama, mount_height: 1.1}
  visibility: {max_range: 15}
  noise: jrdb-like
nav:
  start: [-0.01, -4.01, 0.01, -3.99]
  goal: [-0.01, 3.99, 0.01, 4.01]
  min_distance: 7.9
  time_limit: 25
  robot_radius: 0.3
  v_max: 1.0
  w_max: 1.0
  clearance: 0.1
  robot_visible: false
