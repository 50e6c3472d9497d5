"""Robustness tests of group detectors, in two kinds.

Scenario checks (:mod:`.checks`, ``simcrowd check``): small situations a detector must get
right, each with a pass/fail criterion (a crossing group kept apart, a pair kept together
through dropped boxes, a leaver relabelled in time).

Stress tests (``simcrowd stress``): degradation curves over one-knob severity axes.
:mod:`.plan` reads a stress plan (a base scenario, seeds and axes of severity levels),
:mod:`.run` simulates, senses and caches every (axis, level, seed) cell and scores every
model on the same windows, :mod:`.summary` condenses the long-format results (area under
each curve, drop at the harshest level, an mCE-like score against a reference model) and
:mod:`.plot` draws the curves. ``docs/robustness.md`` and ``docs/checks.md`` show the
default plan's and suite's results.
"""
