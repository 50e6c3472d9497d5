"""GroupNav-v0 and the shipped policies give, bit for bit, the episodes recorded from the
environment before its configuration became a :class:`NavConfig` (``nav_golden.py``)."""

from __future__ import annotations

import json

import pytest
from nav_golden import CASES, FILE, POLICY_CASES, run_case, run_policy

from simcrowd.nav.env import GroupNavEnv

RECORDED = json.loads(FILE.read_text())


@pytest.mark.parametrize("case", CASES, ids=[c[0] for c in CASES])
def test_episode_as_recorded(case):
    name, kwargs, seed, steps = case
    got = run_case(GroupNavEnv, kwargs, seed, steps)
    want = RECORDED[name]
    assert got["digests"] == want["digests"]
    assert got["added_digests"] == want["added_digests"]
    assert got["rewards"] == want["rewards"]
    assert got["terms"] == want["terms"]
    assert got["metrics"] == want["metrics"]


@pytest.mark.parametrize("i", range(len(POLICY_CASES)), ids=[c[0] for c in POLICY_CASES])
def test_policy_episode_as_recorded(i):
    assert run_policy(*POLICY_CASES[i]) == RECORDED["policies"][i]
