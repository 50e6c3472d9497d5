# The default scenario-check suite: `simcrowd check default --model pretrained`.
# Schema: simcrowd/robustness/checks.py (and docs/checks.md). Times in seconds, lengths in meters.
# Every scene is seen by a fixed 360-degree panorama (the JRDB camera) standing at (12, 1)
# and facing +y, so the situations play out 4-8 m in front of it.
description: five small situations a social group detector should get right
checks:
  - name: crossing-groups-stay-apart
    description: two groups of three walk towards each other and pass 1-2 m apart; no member of one is ever predicted with a member of the other
    scenario:
      name: two-groups-crossing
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
    seed: 0
    noise: clean
    windows: {from: 2}
    criterion:
      kind: apart
      between: [{source: west}, {source: east}]
      min_share: 1.0

  - name: pair-with-dropped-boxes
    description: a pair walks past among two people walking alone; with 30 % of the pair's boxes dropped at random it is still predicted together in at least 80 % of the windows
    scenario:
      name: pair-with-gaps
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
    seed: 0
    noise: clean
    drop: {fraction: 0.3, people: {source: pair}}
    windows: {from: 2}
    criterion:
      kind: together
      people: {source: pair}
      min_share: 0.8

  - name: standing-group-with-passers-by
    description: three people stand talking while people walking alone pass 1.5-2.5 m behind them; no passer-by is ever predicted in their group
    scenario:
      name: passers-by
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
    seed: 0
    noise: clean
    windows: {from: 2}
    criterion:
      kind: apart
      between: [{formation: chat}, {source: passers}]
      min_share: 1.0

  - name: leaver-relabelled
    description: a member of a standing group of three walks away; within 2 s of leaving they are predicted apart from their old group, and stay so
    scenario:
      name: leaver
      duration: 16
      world: {bounds: [0, 0, 24, 14]}
      sinks:
        east_exit: [23, 3, 24, 12]
      formations:
        - {name: trio, center: [12, 6], size: 3, leave_rate: 0.06, exits: [east_exit]}
      sensor:
        camera: {type: panorama, pose: [12, 1, 1.5708]}
    seed: 0
    noise: clean
    criterion:
      kind: relabel
      people: {formation: trio}
      max_delay: 2.0

  - name: group-split-by-occluder
    # The visibility model lets people, not obstacles, hide people (docs/sensors.md), so the
    # occluder is a person standing alone between the camera and the group.
    description: a standing group of four (0.8 m circle, 8 m away) is cut in two in the image by a person standing alone 3 m in front of it, who hides the members in the middle (jrdb-like detector and tracker noise); its members on both sides are predicted together in at least 80 % of the windows
    scenario:
      name: occluded-group
      duration: 14
      world: {bounds: [0, 0, 24, 14]}
      formations:
        - {name: group, center: [12, 9], size: 4, radius: 0.8}
        - {name: occluder, center: [12, 6], size: 1, radius: 0.2, idle: 0}
      sensor:
        camera: {type: panorama, pose: [12, 1, 1.5708]}
    # The formations' phases are random: seed 10 puts a visible member on each side of the
    # occluder and the two others behind it (most seeds leave the visible ones on one side).
    seed: 10
    noise: jrdb-like
    windows: {from: 2}
    criterion:
      kind: together
      people: {formation: group}
      min_share: 0.8
