# Cafe terrace: groups around four tables (seated: no idle motion), a standing group at the
# counter, people walking in and out along the pavement; customers join and leave tables.
name: cafe
description: Seated groups around tables and a standing group at the counter; passers-by on the pavement, guests arriving and leaving.
duration: 120
seed: 4
fps: 15
world:
  bounds: [0, 0, 24, 14]
  walls:
    - [[0, 14], [24, 14]]          # building front
    - [[0, 4], [8, 4]]             # terrace edge (planters), open between x = 8 and 16
    - [[16, 4], [24, 4]]
  obstacles:
    - [[9.5, 12.6], [14.5, 12.6], [14.5, 13.6], [9.5, 13.6]]   # counter
    - [[3.6, 7.6], [4.4, 7.6], [4.4, 8.4], [3.6, 8.4]]         # tables
    - [[8.6, 7.6], [9.4, 7.6], [9.4, 8.4], [8.6, 8.4]]
    - [[14.6, 7.6], [15.4, 7.6], [15.4, 8.4], [14.6, 8.4]]
    - [[19.6, 7.6], [20.4, 7.6], [20.4, 8.4], [19.6, 8.4]]
waypoints:
  terrace_gap: {at: [12, 4.5], radius: 1.0}
sinks:
  pavement_w: [0, 0.2, 1, 3.8]
  pavement_e: [23, 0.2, 24, 3.8]
sources:
  - {name: walk_w, area: [0.3, 0.5, 2.5, 3.5], rate: 0.25, initial: 2, route: [pavement_e]}
  - {name: walk_e, area: [21.5, 0.5, 23.7, 3.5], rate: 0.25, initial: 2, route: [pavement_w]}
formations:
  - {name: table1, center: [4, 8], size: 4, radius: 0.85, idle: 0.0, leave_rate: 0.003, exits: [pavement_w]}
  - {name: table2, center: [9, 8], size: 2, radius: 0.85, idle: 0.0, join_rate: 0.01, leave_rate: 0.003, exits: [pavement_w]}
  - {name: table3, center: [15, 8], size: 3, radius: 0.85, idle: 0.0, leave_rate: 0.003, exits: [pavement_e]}
  - {name: table4, center: [20, 8], size: 4, radius: 0.85, idle: 0.0, leave_rate: 0.003, exits: [pavement_e]}
  - {name: counter, center: [12, 11.3], size: 3, join_rate: 0.02, leave_rate: 0.005, exits: [pavement_w, pavement_e]}
