# The jrdb-like stress plan: the default plan's eleven axes (simcrowd/scenarios/stress/default.yaml)
# on the `jrdb-like` noise base instead of `clean`: box jitter 0.04, 5 % random misses plus
# misses from occlusion, truncation and distance, 0.1 ghosts a frame with noisy scores,
# identity switches 0.01, tracks broken after 15 unseen frames, a 3-frame birth delay
# (docs/sensors.md). Each axis starts at the preset's own value of its knob (the base level)
# and goes to the default plan's harshest levels; the scenario knobs are the default plan's.
# `simcrowd stress jrdb-like --model pretrained --model baseline:giou --out DIR` runs it.
# Held out like the check suites: for reporting, never for training or selection.
name: jrdb-like
description: Eleven one-knob degradations of the campus walkway, jrdb-like sensor noise as the base.
scenario: campus
duration: 60          # seconds of campus per cell (about 60 key frames)
seeds: 0-2
noise: jrdb-like      # the base every axis starts from: the JRDB-like detector and tracker (docs/sensors.md)
axes:
  - name: box_jitter
    description: Box jitter (detector box centre noise)
    unit: std, fraction of box size
    parameter: sensor.noise.detector.center_sigma
    levels: [0.04, 0.05, 0.1, 0.2, 0.3]
  - name: miss_rate
    description: Missed detections (every box dropped at random)
    unit: probability per box
    parameter: sensor.noise.detector.miss_base
    levels: [0.05, 0.1, 0.2, 0.35, 0.5]
  - name: false_positives
    description: False positives (ghost boxes)
    unit: new ghosts per frame
    parameter: sensor.noise.detector.fp_rate
    levels: [0.1, 1, 3, 6, 10]
  - name: id_switches
    description: Identity switches (overlapping tracks swap ids)
    unit: probability per overlapping pair and frame
    parameter: sensor.noise.tracker.switch_prob
    levels: [0.01, 0.1, 0.25, 0.5, 1.0]
  - name: fragmentation
    description: Track fragmentation (new id after a gap)
    unit: longest gap a track survives, frames
    parameter: sensor.noise.tracker.max_gap
    levels: [15, 10, 5, 2, 0]
  - name: crowd_density
    description: Crowd density (occlusion follows)
    unit: x people arriving and present at the start
    parameter: scenario.density
    levels: [1, 1.5, 2, 3, 4]
  - name: camera_range
    description: Camera range (people farther are not seen nor annotated)
    unit: meters
    parameter: sensor.visibility.max_range
    levels: [25, 18, 12, 8, 5]
  - name: group_spacing
    description: Group spacing (distance between members)
    unit: x the scenario's spacing
    parameter: scenario.group_spacing
    levels: [1, 1.25, 1.5, 1.75, 2]
  - name: standing_groups
    description: Standing groups (fewer and smaller; walking ones stay)
    unit: x standing formation size (0 = none)
    parameter: scenario.standing_scale
    levels: [1, 0.75, 0.5, 0.25, 0]
  - name: join_leave
    description: Join / leave rate of standing groups
    unit: x the scenario's rates
    parameter: scenario.join_leave_rate
    levels: [1, 5, 20, 50, 100]
  - name: window_length
    description: Window length (track history per key frame)
    unit: frames, 2 video frames apart (16 = 2 s)
    parameter: windows.length
    levels: [16, 12, 8, 4, 2]
