# Plaza: people crossing a 30 x 20 m square in all directions, around a fountain, past
# standing conversational groups that people join and leave.
name: plaza
description: Walkers alone and in groups cross a plaza past a fountain and five standing groups; passers-by join conversations, members leave.
duration: 120
seed: 7
fps: 15
world:
  bounds: [0, 0, 30, 20]
  walls:
    - [[0, 0], [30, 0]]
    - [[0, 20], [30, 20]]
  obstacles:
    - [[13.5, 8.5], [16.5, 8.5], [16.5, 11.5], [13.5, 11.5]]   # fountain
waypoints:
  fountain_n: {at: [15, 15], radius: 1.2}
  fountain_s: {at: [15, 5], radius: 1.2}
sinks:
  west: [0, 1, 1, 19]
  east: [29, 1, 30, 19]
  south_gate: [12, 0.1, 18, 1]
sources:
  - {name: west, area: [1.2, 2, 3, 18], rate: 0.25, initial: 4, route: [fountain_n, east]}
  - {name: east, area: [27, 2, 28.8, 18], rate: 0.25, initial: 4, route: [fountain_s, west]}
  - {name: gate, area: [12, 1.2, 18, 2.5], rate: 0.12, initial: 1, route: [fountain_s, west]}
formations:
  - {name: cafe_corner, center: [6, 15], size: 4, join_rate: 0.02, leave_rate: 0.004, exits: [west, east]}
  - {name: bench, center: [7, 5], size: 3, join_rate: 0.02, leave_rate: 0.004, exits: [west]}
  - {name: meeting, center: [22, 15.5], size: 2, join_rate: 0.03, leave_rate: 0.003, exits: [east]}
  - {name: tourists, center: [23, 5], size: 5, leave_rate: 0.003, exits: [east, south_gate]}
  - {name: chat, center: [15, 17.5], size: 2, join_rate: 0.01, leave_rate: 0.004, exits: [east]}
