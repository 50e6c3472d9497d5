# Navigation: the circle crossing with 20 people (CrowdNav++'s density), otherwise as
# circle-crossing.yaml: social-force people walking to the opposite point of a 4 m circle, the
# robot invisible to them, from (0, -4) to (0, 4) within 25 s. The 20 points are
# 18 degrees apart, none within 15 degrees of the robot's start or goal.
name: circle-crossing-20
description: "CrowdNav++'s setting: 20 people on a 4 m circle walk to the opposite point; the robot, invisible to them, crosses it."
duration: 60
seed: 21
fps: 10
world:
  bounds: [-8, -8, 8, 8]
people:
  speed:  {mean: 1.0, std: 0.0, min: 1.0, max: 1.0}
  radius: {mean: 0.3, std: 0.0, min: 0.3, max: 0.3}
sinks:
  to0: [-4.25, -0.93, -3.65, -0.33]
  to1: [-3.86, -2.12, -3.26, -1.52]
  to2: [-3.13, -3.13, -2.53, -2.53]
  to3: [-2.12, -3.86, -1.52, -3.26]
  to4: [-1.34, -4.16, -0.74, -3.56]
  to5: [0.74, -4.16, 1.34, -3.56]
  to6: [1.52, -3.86, 2.12, -3.26]
  to7: [2.53, -3.13, 3.13, -2.53]
  to8: [3.26, -2.12, 3.86, -1.52]
  to9: [3.65, -0.93, 4.25, -0.33]
  to10: [3.65, 0.33, 4.25, 0.93]
  to11: [3.26, 1.52, 3.86, 2.12]
  to12: [2.53, 2.53, 3.13, 3.13]
  to13: [1.52, 3.26, 2.12, 3.86]
  to14: [0.74, 3.56, 1.34, 4.16]
  to15: [-1.34, 3.56, -0.74, 4.16]
  to16: [-2.12, 3.26, -1.52, 3.86]
  to17: [-3.13, 2.53, -2.53, 3.13]
  to18: [-3.86, 1.52, -3.26, 2.12]
  to19: [-4.25, 0.33, -3.65, 0.93]
sources:
  - {name: p0, area: [3.65, 0.33, 4.25, 0.93], initial: 1, route: [to0], group_sizes: {1: 1}}
  - {name: p1, area: [3.26, 1.52, 3.86, 2.12], initial: 1, route: [to1], group_sizes: {1: 1}}
  - {name: p2, area: [2.53, 2.53, 3.13, 3.13], initial: 1, route: [to2], group_sizes: {1: 1}}
  - {name: p3, area: [1.52, 3.26, 2.12, 3.86], initial: 1, route: [to3], group_sizes: {1: 1}}
  - {name: p4, area: [0.74, 3.56, 1.34, 4.16], initial: 1, route: [to4], group_sizes: {1: 1}}
  - {name: p5, area: [-1.34, 3.56, -0.74, 4.16], initial: 1, route: [to5], group_sizes: {1: 1}}
  - {name: p6, area: [-2.12, 3.26, -1.52, 3.86], initial: 1, route: [to6], group_sizes: {1: 1}}
  - {name: p7, area: [-3.13, 2.53, -2.53, 3.13], initial: 1, route: [to7], group_sizes: {1: 1}}
  - {name: p8, area: [-3.86, 1.52, -3.26, 2.12], initial: 1, route: [to8], group_sizes: {1: 1}}
  - {name: p9, area: [-4.25, 0.33, -3.65, 0.93], initial: 1, route: [to9], group_sizes: {1: 1}}
  - {name: p10, area: [-4.25, -0.93, -3.65, -0.33], initial: 1, route: [to10], group_sizes: {1: 1}}
  - {name: p11, area: [-3.86, -2.12, -3.26, -1.52], initial: 1, route: [to11], group_sizes: {1: 1}}
  - {name: p12, area: [-3.13, -3.13, -2.53, -2.53], initial: 1, route: [to12], group_sizes: {1: 1}}
  - {name: p13, area: [-2.12, -3.86, -1.52, -3.26], initial: 1, route: [to13], group_sizes: {1: 1}}
  - {name: p14, area: [-1.34, -4.16, -0.74, -3.56], initial: 1, route: [to14], group_sizes: {1: 1}}
  - {name: p15, area: [0.74, -4.16, 1.34, -3.56], initial: 1, route: [to15], group_sizes: {1: 1}}
  - {name: p16, area: [1.52, -3.86, 2.12, -3.26], initial: 1, route: [to16], group_sizes: {1: 1}}
  - {name: p17, area: [2.53, -3.13, 3.13, -2.53], initial: 1, route: [to17], group_sizes: {1: 1}}
  - {name: p18, area: [3.26, -2.12, 3.86, -1.52], initial: 1, route: [to18], group_sizes: {1: 1}}
  - {name: p19, area: [3.65, -0.93, 4.25, -0.33], initial: 1, route: [to19], group_sizes: {1: 1}}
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
