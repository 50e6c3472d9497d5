# Bottleneck: 40 people leave a room through a 1.2 m door.
name: bottleneck
description: A crowd evacuates a 10 x 10 m room through a 1.2 m wide door into a corridor.
duration: 90
seed: 3
fps: 15
world:
  bounds: [0, 0, 20, 10]
  walls:
    - [[0, 0], [10, 0], [10, 4.4]]
    - [[10, 5.6], [10, 10], [0, 10], [0, 0]]
    - [[10, 4.4], [20, 4.4]]
    - [[10, 5.6], [20, 5.6]]
waypoints:
  door: {at: [10.6, 5], radius: 0.5}
sinks:
  out: [18.5, 4.5, 20, 5.5]
sources:
  - {name: room, area: [0.5, 0.5, 9.3, 9.5], initial: 40, route: [door, out]}
