"""Stress tests of group detectors: degradation curves over one-knob severity axes.

:mod:`.plan` reads a stress plan (a base scenario, seeds and axes of severity levels),
:mod:`.run` simulates, senses and caches every (axis, level, seed) cell and scores every
model on the same windows, :mod:`.summary` condenses the long-format results (area under
each curve, drop at the harshest level, an mCE-like score against a reference model) and
:mod:`.plot` draws the curves. ``simcrowd stress`` is the command line;
``docs/robustness.md`` shows the default plan's results.
"""
