"""The project installed from its wheel works outside the source tree: a real wheel build
and install into a fresh environment (``tools/wheel_smoke.sh``: the shipped scenarios,
plans and suites are package data; run, demo, check and the navigation environment)."""

from __future__ import annotations

import shutil
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]


@pytest.mark.slow
@pytest.mark.skipif(shutil.which("bash") is None, reason="needs bash")
def test_the_wheel_ships_the_scenarios_and_runs_outside_the_tree(tmp_path):
    env = {"PATH": f"{Path(sys.executable).parent}:/usr/bin:/bin", "HOME": str(tmp_path)}
    done = subprocess.run(
        ["bash", "tools/wheel_smoke.sh", str(tmp_path / "smoke")],
        cwd=ROOT,
        env=env,
        capture_output=True,
        text=True,
        timeout=600,
    )
    assert done.returncode == 0, done.stdout[-2000:] + done.stderr[-2000:]
    assert f"simcrowd from {tmp_path / 'smoke' / 'venv'}" in done.stdout
    assert "20 shipped files load" in done.stdout and "wheel: ok" in done.stdout
