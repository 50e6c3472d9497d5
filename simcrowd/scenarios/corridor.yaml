# Bidirectional corridor: two opposing flows in a 4 m wide, 30 m long corridor.
name: corridor
description: Two opposing flows of people alone and small groups in a 4 m wide corridor; lanes form.
duration: 60
seed: 1
fps: 15
world:
  bounds: [0, 0, 30, 4]
  walls:
    - [[0, 0], [30, 0]]
    - [[0, 4], [30, 4]]
sinks:
  east_end: [28.5, 0.2, 30, 3.8]
  west_end: [0, 0.2, 1.5, 3.8]
waypoints:
  middle: {at: [15, 2], radius: 2.0}
sources:
  - name: from_west
    area: [0.3, 0.4, 2.5, 3.6]
    rate: 0.5
    initial: 6
    route: [east_end]
  - name: from_east
    area: [27.5, 0.4, 29.7, 3.6]
    rate: 0.5
    initial: 6
    route: [west_end]
