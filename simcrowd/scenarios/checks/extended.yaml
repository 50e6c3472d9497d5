# The extended scenario-check suite: `simcrowd check extended --model pretrained`.
#
# HELD OUT. This suite was written before any retrained model was scored on it. It is for
# reporting only: never train on its scenes, seeds or layouts, and never choose a model, an
# epoch, a k rule, a recipe or an inference setting by its results. Training and selection
# use their own seed streams and the validation data of the recipe (docs/recipes.md).
#
# Schema: simcrowd/robustness/checks.py (and docs/checks.md). Times in seconds, lengths in
# meters. The first twenty checks vary the five situations of the default suite (group
# sizes, seeds, noise presets, dropped boxes, cameras); the last five are new situations:
# crossing at an angle, overtaking, a walking group passing a standing group (two of them)
# and a group of five cut by two occluders. Unless a check says otherwise the scene is seen
# by a fixed 360-degree panorama (the JRDB camera) at (12, 1) facing +y.
description: twenty-five variations and new situations a social group detector should get right
checks:
  # ---------------------------------------------------------------- crossing groups
  - name: crossing-trios-seed-3
    description: the default crossing (two groups of three walk towards each other and pass, their nearest members 0.4 m apart) with another seed; never joined
    scenario:
      name: two-trios-crossing
      duration: 14
      world: {bounds: [0, 0, 24, 14]}
      sinks:
        west_exit: [0, 5, 1, 10]
        east_exit: [23, 5, 24, 10]
      sources:
        - {name: west, area: [1.5, 6.5, 3.5, 9.5], initial: 1, route: [east_exit], group_sizes: {3: 1}}
        - {name: east, area: [20.5, 4.5, 22.5, 7.5], initial: 1, route: [west_exit], group_sizes: {3: 1}}
      sensor:
        camera: {type: panorama, pose: [12, 1, 1.5708]}
    seed: 3
    noise: clean
    windows: {from: 2}
    criterion: {kind: apart, between: [{source: west}, {source: east}], min_share: 1.0}

  - name: crossing-pairs
    description: two pairs walk towards each other and pass, their nearest members 0.4 m apart; never joined
    scenario:
      name: two-pairs-crossing
      duration: 14
      world: {bounds: [0, 0, 24, 14]}
      sinks:
        west_exit: [0, 5, 1, 10]
        east_exit: [23, 5, 24, 10]
      sources:
        - {name: west, area: [1.5, 7, 3.5, 9], initial: 1, route: [east_exit], group_sizes: {2: 1}}
        - {name: east, area: [20.5, 5, 22.5, 7], initial: 1, route: [west_exit], group_sizes: {2: 1}}
      sensor:
        camera: {type: panorama, pose: [12, 1, 1.5708]}
    seed: 1
    noise: clean
    windows: {from: 2}
    criterion: {kind: apart, between: [{source: west}, {source: east}], min_share: 1.0}

  - name: crossing-fours-jrdb-like
    description: two groups of four walk towards each other and pass (nearest members 0.4 m apart), seen through the tracker with jrdb-like noise; joined in at most one window in ten
    scenario:
      name: two-fours-crossing
      duration: 14
      world: {bounds: [0, 0, 24, 14]}
      sinks:
        west_exit: [0, 5, 1, 11]
        east_exit: [23, 4, 24, 10]
      sources:
        - {name: west, area: [1.2, 7, 3.8, 10], initial: 1, route: [east_exit], group_sizes: {4: 1}}
        - {name: east, area: [20.2, 4, 22.8, 7], initial: 1, route: [west_exit], group_sizes: {4: 1}}
      sensor:
        camera: {type: panorama, pose: [12, 1, 1.5708]}
    seed: 2
    noise: jrdb-like
    windows: {from: 2}
    criterion: {kind: apart, between: [{source: west}, {source: east}], min_share: 0.9}

  - name: crossing-trios-pinhole
    description: the default crossing seen by a forward pinhole camera (70-degree field of view) at (12, 0.5) facing +y; never joined
    scenario:
      name: two-trios-crossing-pinhole
      duration: 14
      world: {bounds: [0, 0, 24, 14]}
      sinks:
        west_exit: [0, 5, 1, 10]
        east_exit: [23, 5, 24, 10]
      sources:
        - {name: west, area: [1.5, 6.5, 3.5, 9.5], initial: 1, route: [east_exit], group_sizes: {3: 1}}
        - {name: east, area: [20.5, 4.5, 22.5, 7.5], initial: 1, route: [west_exit], group_sizes: {3: 1}}
      sensor:
        camera: {type: pinhole, pose: [12, 0.5, 1.5708]}
    seed: 4
    noise: clean
    windows: {from: 2}
    criterion: {kind: apart, between: [{source: west}, {source: east}], min_share: 1.0}

  - name: crossing-trios-robot-camera
    description: the default crossing seen from a robot driving west to east along y = 2 at 0.6 m/s (the panorama moves with it); never joined
    scenario:
      name: two-trios-crossing-robot
      duration: 14
      world: {bounds: [0, 0, 24, 14]}
      sinks:
        west_exit: [0, 5, 1, 10]
        east_exit: [23, 5, 24, 10]
      sources:
        - {name: west, area: [1.5, 6.5, 3.5, 9.5], initial: 1, route: [east_exit], group_sizes: {3: 1}}
        - {name: east, area: [20.5, 4.5, 22.5, 7.5], initial: 1, route: [west_exit], group_sizes: {3: 1}}
      robot: {path: [[8, 2], [16, 2]], speed: 0.6, radius: 0.4}
    seed: 0
    noise: clean
    windows: {from: 2}
    criterion: {kind: apart, between: [{source: west}, {source: east}], min_share: 1.0}

  # ---------------------------------------------------------------- dropped boxes
  - name: pair-with-half-boxes-dropped
    description: a pair walks west in front of the camera, turns and walks back east, among people walking alone, with 50 % of the pair's boxes dropped; together in at least 70 % of the windows
    scenario:
      name: pair-with-more-gaps
      duration: 26
      world: {bounds: [0, 0, 24, 14]}
      waypoints:
        turn: {at: [3, 7], radius: 1.0}
      sinks:
        west_exit: [0, 3, 1, 11]
        east_exit: [23, 3, 24, 11]
      sources:
        - {name: pair, area: [19, 6, 21, 8], initial: 1, route: [turn, east_exit], group_sizes: {2: 1}}
        - {name: singles, area: [1.5, 4, 4, 9.5], initial: 2, rate: 0.1, route: [east_exit], group_sizes: {1: 1}}
      sensor:
        camera: {type: panorama, pose: [12, 1, 1.5708]}
    seed: 2
    noise: clean
    drop: {fraction: 0.5, people: {source: pair}}
    windows: {from: 2}
    criterion: {kind: together, people: {source: pair}, min_share: 0.7}

  - name: trio-with-dropped-boxes
    description: a group of three walks past three people walking alone, with 30 % of the trio's boxes dropped; together in at least 80 % of the windows
    scenario:
      name: trio-with-gaps
      duration: 14
      world: {bounds: [0, 0, 24, 14]}
      sinks:
        west_exit: [0, 3, 1, 11]
        east_exit: [23, 3, 24, 11]
      sources:
        - {name: trio, area: [1.5, 5.5, 3.5, 8.5], initial: 1, route: [east_exit], group_sizes: {3: 1}}
        - {name: singles, area: [19, 4, 22.5, 9.5], initial: 3, route: [west_exit], group_sizes: {1: 1}}
      sensor:
        camera: {type: panorama, pose: [12, 1, 1.5708]}
    seed: 1
    noise: clean
    drop: {fraction: 0.3, people: {source: trio}}
    windows: {from: 2}
    criterion: {kind: together, people: {source: trio}, min_share: 0.8}

  - name: pair-with-dropped-boxes-jrdb-like
    description: the default pair with 30 % of its boxes dropped on top of jrdb-like detector and tracker noise; together in at least 70 % of the windows
    scenario:
      name: pair-with-gaps-noisy
      duration: 14
      world: {bounds: [0, 0, 24, 14]}
      sinks:
        west_exit: [0, 3, 1, 11]
        east_exit: [23, 3, 24, 11]
      sources:
        - {name: pair, area: [1.5, 6, 3.5, 8], initial: 1, route: [east_exit], group_sizes: {2: 1}}
        - {name: singles, area: [19, 4, 22.5, 9.5], initial: 2, route: [west_exit], group_sizes: {1: 1}}
      sensor:
        camera: {type: panorama, pose: [12, 1, 1.5708]}
    seed: 2
    noise: jrdb-like
    drop: {fraction: 0.3, people: {source: pair}}
    windows: {from: 2}
    criterion: {kind: together, people: {source: pair}, min_share: 0.7}

  - name: groups-with-everyone-dropped
    description: a pair and a group of four walk east among people walking alone west, 20 % of everybody's boxes dropped, seen from the north side at (12, 13) facing -y; both groups together in at least 80 % of the windows
    scenario:
      name: groups-with-gaps-north
      duration: 14
      world: {bounds: [0, 0, 24, 14]}
      sinks:
        west_exit: [0, 3, 1, 11]
        east_exit: [23, 3, 24, 11]
      sources:
        - {name: pair, area: [1.5, 8.5, 3.5, 10.5], initial: 1, route: [east_exit], group_sizes: {2: 1}}
        - {name: four, area: [1.2, 4, 3.8, 7], initial: 1, route: [east_exit], group_sizes: {4: 1}}
        - {name: singles, area: [19, 4, 22.5, 10], initial: 3, route: [west_exit], group_sizes: {1: 1}}
      sensor:
        camera: {type: panorama, pose: [12, 13, -1.5708]}
    seed: 3
    noise: clean
    drop: {fraction: 0.2}
    windows: {from: 2}
    criterion: {kind: together, people: grouped, min_share: 0.8}

  # ---------------------------------------------------------------- standing group, passers-by
  - name: standing-pair-with-passers-by
    description: two people stand talking while people walking alone pass behind them (nearest 1.4 m); no passer-by is ever predicted with them
    scenario:
      name: pair-passers-by
      duration: 16
      world: {bounds: [0, 0, 24, 14]}
      sinks:
        east_exit: [23, 3, 24, 12]
      sources:
        - {name: passers, area: [1.5, 7.2, 3.5, 9.2], initial: 2, rate: 0.4, route: [east_exit], group_sizes: {1: 1}}
      formations:
        - {name: chat, center: [12, 5.5], size: 2}
      sensor:
        camera: {type: panorama, pose: [12, 1, 1.5708]}
    seed: 1
    noise: clean
    windows: {from: 2}
    criterion: {kind: apart, between: [{formation: chat}, {source: passers}], min_share: 1.0}

  - name: standing-five-with-passers-by
    description: five people stand talking (1 m circle) while people walking alone pass behind them (nearest 1.4 m); no passer-by is ever predicted in their group
    scenario:
      name: five-passers-by
      duration: 16
      world: {bounds: [0, 0, 24, 14]}
      sinks:
        east_exit: [23, 3, 24, 12]
      sources:
        - {name: passers, area: [1.5, 8, 3.5, 10], initial: 2, rate: 0.4, route: [east_exit], group_sizes: {1: 1}}
      formations:
        - {name: chat, center: [12, 5.5], size: 5, radius: 1.0}
      sensor:
        camera: {type: panorama, pose: [12, 1, 1.5708]}
    seed: 2
    noise: clean
    windows: {from: 2}
    criterion: {kind: apart, between: [{formation: chat}, {source: passers}], min_share: 1.0}

  - name: standing-trio-with-passing-pairs
    description: three people stand talking while pairs walk past just behind them (nearest members 0.75 m apart); no passer is ever predicted in their group
    scenario:
      name: passing-pairs
      duration: 16
      world: {bounds: [0, 0, 24, 14]}
      sinks:
        east_exit: [23, 3, 24, 12]
      sources:
        - {name: passers, area: [1.5, 8, 3.5, 10], initial: 1, rate: 0.25, route: [east_exit], group_sizes: {2: 1}}
      formations:
        - {name: chat, center: [12, 5.5], size: 3}
      sensor:
        camera: {type: panorama, pose: [12, 1, 1.5708]}
    seed: 0
    noise: clean
    windows: {from: 2}
    criterion: {kind: apart, between: [{formation: chat}, {source: passers}], min_share: 1.0}

  - name: standing-trio-with-passers-by-jrdb-like
    description: the default passers-by scene with another seed (nearest passer 0.7 m), seen through the tracker with jrdb-like noise; a passer-by joined in at most one window in ten
    scenario:
      name: passers-by-noisy
      duration: 16
      world: {bounds: [0, 0, 24, 14]}
      sinks:
        east_exit: [23, 3, 24, 12]
      sources:
        - {name: passers, area: [1.5, 7.5, 3.5, 9.5], initial: 2, rate: 0.4, route: [east_exit], group_sizes: {1: 1}}
      formations:
        - {name: chat, center: [12, 5.5], size: 3}
      sensor:
        camera: {type: panorama, pose: [12, 1, 1.5708]}
    seed: 3
    noise: jrdb-like
    windows: {from: 2}
    criterion: {kind: apart, between: [{formation: chat}, {source: passers}], min_share: 0.9}

  # ---------------------------------------------------------------- leavers
  - name: leaver-from-four
    description: a member of a standing group of four walks away; within 2 s of leaving they are predicted apart from their old group, and stay so
    scenario:
      name: leaver-four
      duration: 16
      world: {bounds: [0, 0, 24, 14]}
      sinks:
        east_exit: [23, 3, 24, 12]
      formations:
        - {name: four, center: [12, 6], size: 4, leave_rate: 0.06, exits: [east_exit]}
      sensor:
        camera: {type: panorama, pose: [12, 1, 1.5708]}
    seed: 1
    noise: clean
    criterion: {kind: relabel, people: {formation: four}, max_delay: 2.0}

  - name: leaver-from-pair
    description: one of two people standing together walks away (the pair dissolves); within 2 s they are predicted apart, and stay so
    scenario:
      name: leaver-pair
      duration: 20
      world: {bounds: [0, 0, 24, 14]}
      sinks:
        west_exit: [0, 3, 1, 12]
      formations:
        - {name: pair, center: [12, 6], size: 2, leave_rate: 0.08, exits: [west_exit]}
      sensor:
        camera: {type: panorama, pose: [12, 1, 1.5708]}
    seed: 2
    noise: clean
    criterion: {kind: relabel, people: {formation: pair}, max_delay: 2.0}

  - name: leaver-from-five-jrdb-like
    description: a member of a standing group of five walks away, seen through the tracker with jrdb-like noise; within 2.5 s they are predicted apart, and stay so
    scenario:
      name: leaver-five-noisy
      duration: 18
      world: {bounds: [0, 0, 24, 14]}
      sinks:
        east_exit: [23, 3, 24, 12]
      formations:
        - {name: five, center: [12, 6], size: 5, radius: 1.0, leave_rate: 0.05, exits: [east_exit]}
      sensor:
        camera: {type: panorama, pose: [12, 1, 1.5708]}
    seed: 1
    noise: jrdb-like
    criterion: {kind: relabel, people: {formation: five}, max_delay: 2.5}

  - name: leaver-from-trio-side-camera
    description: the default leaver scene (a member of a standing trio walks away) with another seed, seen from the side at (2, 6) facing +x; within 2 s they are predicted apart, and stay so
    scenario:
      name: leaver-side
      duration: 16
      world: {bounds: [0, 0, 24, 14]}
      sinks:
        north_exit: [3, 13, 21, 14]
      formations:
        - {name: trio, center: [8, 6], size: 3, leave_rate: 0.06, exits: [north_exit]}
      sensor:
        camera: {type: panorama, pose: [2, 6, 0]}
    seed: 4
    noise: clean
    criterion: {kind: relabel, people: {formation: trio}, max_delay: 2.0}

  # ---------------------------------------------------------------- occluders
  - name: trio-split-by-occluder
    description: a standing group of three (0.8 m circle, 8 m away) behind a person standing alone 3 m in front of it (jrdb-like noise); together in at least 80 % of the windows
    scenario:
      name: occluded-trio
      duration: 14
      world: {bounds: [0, 0, 24, 14]}
      formations:
        - {name: group, center: [12, 9], size: 3, radius: 0.8}
        - {name: occluder, center: [12, 6], size: 1, radius: 0.2, idle: 0}
      sensor:
        camera: {type: panorama, pose: [12, 1, 1.5708]}
    seed: 4
    noise: jrdb-like
    windows: {from: 2}
    criterion: {kind: together, people: {formation: group}, min_share: 0.8}

  - name: four-split-by-occluder-clean
    description: the default occluded group of four with a clean sensor on the tracker's boxes (the hidden members are missed while hidden, no other noise); together in at least 80 % of the windows
    scenario:
      name: occluded-four-clean
      duration: 14
      world: {bounds: [0, 0, 24, 14]}
      formations:
        - {name: group, center: [12, 9], size: 4, radius: 0.8}
        - {name: occluder, center: [12, 6], size: 1, radius: 0.2, idle: 0}
      sensor:
        camera: {type: panorama, pose: [12, 1, 1.5708]}
    seed: 10
    noise: clean
    boxes: detections
    windows: {from: 2}
    criterion: {kind: together, people: {formation: group}, min_share: 0.8}

  - name: four-behind-occluder-harsh
    description: a standing group of four 7 m away behind a person standing alone 3.5 m in front of it, harsh detector and tracker noise; together in at least 60 % of the windows
    scenario:
      name: occluded-four-harsh
      duration: 14
      world: {bounds: [0, 0, 24, 14]}
      formations:
        - {name: group, center: [12, 8], size: 4, radius: 0.8}
        - {name: occluder, center: [12, 4.5], size: 1, radius: 0.2, idle: 0}
      sensor:
        camera: {type: panorama, pose: [12, 1, 1.5708]}
    seed: 5
    noise: harsh
    windows: {from: 2}
    criterion: {kind: together, people: {formation: group}, min_share: 0.6}

  # ---------------------------------------------------------------- new situations
  - name: crossing-at-an-angle
    description: a group of three walking east and a group of three walking north cross at right angles (nearest members 1 m apart), seen from (6, 3) facing north-east; never joined
    scenario:
      name: perpendicular-crossing
      duration: 14
      world: {bounds: [0, 0, 24, 16]}
      sinks:
        east_exit: [23, 4, 24, 12]
        north_exit: [8, 15, 18, 16]
      sources:
        - {name: eastbound, area: [1.5, 7, 3.5, 10], initial: 1, route: [east_exit], group_sizes: {3: 1}}
        - {name: northbound, area: [11.5, 1.2, 14.5, 3.2], initial: 1, route: [north_exit], group_sizes: {3: 1}}
      sensor:
        camera: {type: panorama, pose: [6, 3, 0.7854]}
    seed: 0
    noise: clean
    windows: {from: 2}
    criterion: {kind: apart, between: [{source: eastbound}, {source: northbound}], min_share: 1.0}

  - name: overtaking-group
    description: a fast pair walks up behind a slow group of three on a lane beside it and overtakes it (nearest members about 0.6 m apart); never joined
    scenario:
      name: overtaking
      duration: 20
      world: {bounds: [0, 0, 30, 14]}
      sinks:
        east_exit: [29, 3, 30, 11]
      sources:
        - {name: slow, area: [6, 5, 8, 6.8], initial: 1, route: [east_exit], group_sizes: {3: 1}}
        - {name: fast, area: [1, 7.6, 3, 9.2], initial: 1, route: [east_exit], group_sizes: {2: 1}}
      people:
        speed: {mean: 1.2, std: 0.45, min: 0.5, max: 2.2}
      sensor:
        camera: {type: panorama, pose: [15, 1, 1.5708]}
    seed: 1
    noise: clean
    windows: {from: 2}
    criterion: {kind: apart, between: [{source: slow}, {source: fast}], min_share: 1.0}

  - name: group-walks-past-standing-group
    description: a walking group of three passes a standing group of four, the nearest members 1.7 m apart; no walker is ever predicted in the standing group
    scenario:
      name: walkers-past-standing
      duration: 16
      world: {bounds: [0, 0, 24, 14]}
      sinks:
        east_exit: [23, 3, 24, 12]
      sources:
        - {name: walkers, area: [1.5, 7.2, 3.5, 9.7], initial: 1, route: [east_exit], group_sizes: {3: 1}}
      formations:
        - {name: standing, center: [12, 5.8], size: 4}
      sensor:
        camera: {type: panorama, pose: [12, 1, 1.5708]}
    seed: 0
    noise: clean
    windows: {from: 2}
    criterion: {kind: apart, between: [{formation: standing}, {source: walkers}], min_share: 1.0}

  - name: pair-walks-past-standing-pair-jrdb-like
    description: a walking pair passes a standing pair (nearest members 1.5 m apart), seen through the tracker with jrdb-like noise; walkers joined to the standing pair in at most one window in ten
    scenario:
      name: pair-past-standing-pair
      duration: 16
      world: {bounds: [0, 0, 24, 14]}
      sinks:
        west_exit: [0, 3, 1, 12]
      sources:
        - {name: walkers, area: [20.5, 6.5, 22.5, 8.5], initial: 1, route: [west_exit], group_sizes: {2: 1}}
      formations:
        - {name: standing, center: [12, 5.3], size: 2}
      sensor:
        camera: {type: panorama, pose: [12, 1, 1.5708]}
    seed: 1
    noise: jrdb-like
    windows: {from: 2}
    criterion: {kind: apart, between: [{formation: standing}, {source: walkers}], min_share: 0.9}

  - name: five-split-by-two-occluders
    description: a standing group of five (1.1 m circle, 8 m away) behind two people standing alone 3 m in front of it, 1.4 m apart, who hide some of its members (jrdb-like noise); together in at least 70 % of the windows
    scenario:
      name: five-two-occluders
      duration: 14
      world: {bounds: [0, 0, 24, 14]}
      formations:
        - {name: group, center: [12, 9], size: 5, radius: 1.1}
        - {name: left_occluder, center: [11.3, 6], size: 1, radius: 0.2, idle: 0}
        - {name: right_occluder, center: [12.7, 6], size: 1, radius: 0.2, idle: 0}
      sensor:
        camera: {type: panorama, pose: [12, 1, 1.5708]}
    seed: 0
    noise: jrdb-like
    windows: {from: 2}
    criterion: {kind: together, people: {formation: group}, min_share: 0.7}
