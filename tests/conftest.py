"""Shared test set-up: ``tests/helpers`` holds modules that build small scenes for several
test folders (``from sensor_crowd import walking_crowd``); the repository root is importable,
so the benchmarks are the package ``benchmarks`` (``import benchmarks.sim_to_real``)."""

import subprocess
import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).parent / "helpers"))
if str(Path(__file__).parents[1]) not in sys.path:
    sys.path.insert(0, str(Path(__file__).parents[1]))


@pytest.fixture
def read_only_folder(tmp_path):
    """A folder on a read-only tmpfs (a write fails however the process is privileged, which
    permissions do not give under root); skipped where mounting is not permitted."""
    ro = tmp_path / "ro"
    ro.mkdir()
    done = subprocess.run(
        ["mount", "-t", "tmpfs", "-o", "ro,size=1m", "tmpfs", str(ro)], capture_output=True
    )
    if done.returncode != 0:
        pytest.skip(f"cannot mount a read-only tmpfs here: {done.stderr.decode().strip()}")
    try:
        yield ro
    finally:
        subprocess.run(["umount", str(ro)], check=True)
