# Queue: people line up at a ticket window, are served one unit (person or group) at a
# time, and leave; others walk past.
name: queue
description: Customers, alone and in groups, queue at a ticket window and leave after service; passers-by walk by.
duration: 120
seed: 8
fps: 15
world:
  bounds: [0, 0, 20, 12]
  walls:
    - [[0, 12], [20, 12]]
    - [[0, 0], [20, 0]]
  obstacles:
    - [[8.5, 11], [11.5, 11], [11.5, 11.8], [8.5, 11.8]]   # ticket window
sinks:
  west: [0, 0.5, 1, 11.5]
  east: [19, 0.5, 20, 11.5]
queues:
  - {name: tickets, head: [10, 10.3], direction: [0, -1], spacing: 0.75, service_time: 6, exit: east}
sources:
  - {name: customers, area: [1.2, 2, 3, 6], rate: 0.1, initial: 3, route: [tickets], group_sizes: {1: 0.7, 2: 0.3}}
  - {name: past_w, area: [1.2, 1, 3, 3], rate: 0.15, route: [east]}
  - {name: past_e, area: [17, 1, 18.8, 3], rate: 0.15, route: [west]}
