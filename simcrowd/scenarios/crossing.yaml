# Crossing flows: two perpendicular streams meet in the middle of a 20 x 20 m square.
name: crossing
description: Two perpendicular flows (west to east, south to north) cross in an open square.
duration: 90
seed: 2
fps: 15
world:
  bounds: [0, 0, 20, 20]
sinks:
  east: [19, 7, 20, 13]
  north: [7, 19, 13, 20]
sources:
  - {name: west, area: [0.2, 7.5, 2, 12.5], rate: 0.5, initial: 3, route: [east]}
  - {name: south, area: [7.5, 0.2, 12.5, 2], rate: 0.5, initial: 3, route: [north]}
