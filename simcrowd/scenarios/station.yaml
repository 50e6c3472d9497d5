# Dense station hall: four entrances, platforms stairs, pillars, waiting groups.
name: station
description: A busy station hall with pillars; flows between four entrances and two platform stairs cross; groups wait under the departure board.
duration: 120
seed: 5
fps: 15
world:
  bounds: [0, 0, 40, 24]
  walls:
    - [[0, 0], [40, 0]]
    - [[0, 24], [40, 24]]
  obstacles:
    - [[9.5, 7.5], [10.5, 7.5], [10.5, 8.5], [9.5, 8.5]]
    - [[9.5, 15.5], [10.5, 15.5], [10.5, 16.5], [9.5, 16.5]]
    - [[29.5, 7.5], [30.5, 7.5], [30.5, 8.5], [29.5, 8.5]]
    - [[29.5, 15.5], [30.5, 15.5], [30.5, 16.5], [29.5, 16.5]]
sinks:
  west: [0, 2, 1, 22]
  east: [39, 2, 40, 22]
  stairs_n: [16, 23, 24, 24]
  stairs_s: [16, 0, 24, 1]
sources:
  - {name: west, area: [1.2, 3, 3, 21], rate: 0.6, initial: 16, route: [east]}
  - {name: east, area: [37, 3, 38.8, 21], rate: 0.6, initial: 16, route: [west]}
  - {name: stairs_n, area: [16, 21, 24, 22.8], rate: 0.4, initial: 8, route: [stairs_s]}
  - {name: stairs_s, area: [16, 1.2, 24, 3], rate: 0.4, initial: 8, route: [stairs_n]}
formations:
  - {name: board1, center: [14, 12], size: 3, leave_rate: 0.005, join_rate: 0.01, exits: [stairs_n, stairs_s]}
  - {name: board2, center: [26, 12], size: 4, leave_rate: 0.005, exits: [stairs_n, stairs_s]}
  - {name: pillar_chat, center: [31.5, 8], size: 2, leave_rate: 0.004, exits: [east]}
