"""Configuration sits at the bottom: loading scenarios loads no simulator or sensor model."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).parents[3]


def _loaded(statement: str) -> set[str]:
    code = f"{statement}; import sys; print(' '.join(sorted(m for m in sys.modules if m.startswith(('simcrowd', 'groupdet')))))"
    out = subprocess.run(
        [sys.executable, "-c", code], cwd=ROOT, capture_output=True, text=True, check=True
    )
    return set(out.stdout.split())


def test_import_scenario_loads_only_configuration_records():
    loaded = _loaded("import simcrowd.scenario")
    assert "simcrowd.sensors.config" in loaded
    sensor_models = {"cameras", "visibility", "noise", "pipeline", "records", "windows"}
    assert not {m for m in loaded if m.rsplit(".", 1)[-1] in sensor_models}, loaded
    assert (
        not {"simcrowd.crowd.simulation", "simcrowd.crowd.world", "simcrowd.crowd.groups"} & loaded
    )


def test_loading_a_shipped_scenario_still_loads_no_sensor_model():
    loaded = _loaded("import simcrowd.scenario as s; s.open_scenario('campus')")
    assert "simcrowd.sensors.pipeline" not in loaded and "simcrowd.sensors.cameras" not in loaded
