"""What a stress plan's axis may set (:data:`KNOBS`) and what one (axis, level) changes
(:func:`cell_setup`: a :class:`CellSetup` of the world's variation, the sensor and the
windows).

A knob is a key path: ``sensor.noise.detector.<field>``, ``sensor.noise.tracker.<field>``,
``sensor.visibility.<field>`` (the fields of :mod:`simcrowd.sensors.config`),
``scenario.<factor>`` (:data:`SCENARIO_KNOBS`, applied as a
:class:`~simcrowd.datasets.randomize.Variation` of the base scenario) or
``windows.length`` / ``windows.stride`` (frames). :mod:`simcrowd.robustness.plan`, which
reads the plans, re-exports every name here.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields, replace
from typing import Any

from groupdet.datasets.jrdb import KEY_EVERY, STRIDE, WINDOW_FRAMES

from ..datasets.randomize import Variation, apply_variation, scaled_spacing
from ..scenario import Scenario
from ..sensors.config import DetectorNoise, SensorConfig, TrackerNoise, VisibilityConfig

__all__ = [
    "Knob",
    "KNOBS",
    "SCENARIO_KNOBS",
    "CellSetup",
    "identity_variation",
    "base_value",
    "cell_setup",
]


@dataclass(frozen=True)
class Knob:
    """A parameter an axis may set.

    Attributes:
        name: the key path written in a plan's ``parameter``.
        kind: ``"sensor"``, ``"scenario"`` or ``"windows"``.
        value: ``"float"``, ``"int"`` or ``"int|None"`` (what a level may be).
        doc: what it is, with its unit.
    """

    name: str
    kind: str
    value: str
    doc: str


#: ``scenario.*`` knobs: name -> (the :class:`~simcrowd.datasets.randomize.Variation` fields it sets, doc).
SCENARIO_KNOBS: dict[str, tuple[tuple[str, ...], str]] = {
    "density": (
        ("density",),
        "factor on every source's rate and initial count (crowd density; occlusion follows)",
    ),
    "group_spacing": (
        ("group_spacing",),
        "factor on the scenario's group_spacing (members' distance; result within [0.5, 2])",
    ),
    "speed": (("speed_mean",), "factor on the walking speed's mean, min and max"),
    "group_share": (
        ("group_share",),
        "factor on the weights of group sizes >= 2 (share of people in groups)",
    ),
    "join_leave_rate": (
        ("join_rate", "leave_rate"),
        "factor on every formation's join and leave rates (capped at 10 /s)",
    ),
    "join_rate": (("join_rate",), "factor on every formation's join rate"),
    "leave_rate": (("leave_rate",), "factor on every formation's leave rate"),
    "standing_scale": (
        ("formation_size",),
        "factor on every standing formation's size, rounded; a formation left "
        "with fewer than 1 member is dropped (0: no standing groups, only walking ones)",
    ),
}


def _field_kind(cls: type, name: str) -> str:
    t = str(next(f.type for f in fields(cls) if f.name == name)).replace(" ", "")
    return {"float": "float", "int": "int", "int|None": "int|None"}.get(t, "float")


def _knobs() -> dict[str, Knob]:
    out: dict[str, Knob] = {}
    for prefix, cls, doc in (
        ("sensor.noise.detector", DetectorNoise, "detector noise field (simcrowd.sensors.noise)"),
        ("sensor.noise.tracker", TrackerNoise, "tracker noise field (simcrowd.sensors.noise)"),
        ("sensor.visibility", VisibilityConfig, "visibility field (simcrowd.sensors.visibility)"),
    ):
        for f in fields(cls):
            out[f"{prefix}.{f.name}"] = Knob(
                f"{prefix}.{f.name}", "sensor", _field_kind(cls, f.name), doc
            )
    for name, (_, doc) in SCENARIO_KNOBS.items():
        out[f"scenario.{name}"] = Knob(f"scenario.{name}", "scenario", "float", doc)
    out["windows.length"] = Knob(
        "windows.length", "windows", "int", "frames per evaluation window (JRDB-Act: 16)"
    )
    out["windows.stride"] = Knob(
        "windows.stride", "windows", "int", "frames between a window's frames (JRDB-Act: 2)"
    )
    return out


#: Every parameter an axis may set, by the key path a plan names it with.
KNOBS: dict[str, Knob] = _knobs()


# ----------------------------------------------------------------------------- cells


@dataclass(frozen=True, eq=False)
class CellSetup:
    """What one (axis, level) changes: the world's variation, the sensor, the windows.

    Attributes:
        variation: applied to the base scenario (:func:`identity_variation` for sensor and
            window axes).
        sensor: the sensor configuration.
        length, stride, step: the windows' frames, frame spacing and key-frame spacing.
    """

    variation: Variation
    sensor: SensorConfig
    length: int = WINDOW_FRAMES
    stride: int = STRIDE
    step: int = KEY_EVERY

    def scenario(self, base: Scenario) -> Scenario:
        """The base scenario with :attr:`variation` applied (the base itself for the identity)."""
        return (
            base
            if self.variation == identity_variation()
            else apply_variation(base, self.variation)
        )


def identity_variation() -> Variation:
    """The variation that changes nothing (every factor 1, nothing dropped)."""
    return Variation(
        strength=0.0,
        group_spacing=1.0,
        speed_mean=1.0,
        speed_std=1.0,
        density=1.0,
        group_share=1.0,
        group_growth=1.0,
        formation_size=1.0,
        join_rate=1.0,
        leave_rate=1.0,
        drop_probability=0.0,
        dropped=(),
        noise=None,
    )


def _as_kind(value: Any, kind: str) -> Any:
    """``value`` as a knob value of ``kind``, or raise ``ValueError`` saying what was expected."""
    if kind == "int|None" and value is None:
        return None
    if kind.startswith("int"):
        if isinstance(value, bool) or not isinstance(value, int):
            raise ValueError(
                "expected an integer"
                + (" or null" if kind == "int|None" else "")
                + f", got {value!r}"
            )
        return int(value)
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
        raise ValueError(f"expected a finite number, got {value!r}")
    return float(value)


def base_value(parameter: str, sensor: SensorConfig) -> Any:
    """The knob's value in the base set-up (what ``levels[0]`` must be)."""
    knob = KNOBS[parameter]
    if knob.kind == "scenario":
        return 1.0
    if knob.kind == "windows":
        return WINDOW_FRAMES if parameter == "windows.length" else STRIDE
    part, _, name = parameter.removeprefix("sensor.").rpartition(".")
    record = {
        "noise.detector": sensor.noise.detector,
        "noise.tracker": sensor.noise.tracker,
        "visibility": sensor.visibility,
    }[part]
    return getattr(record, name)


def cell_setup(
    plan_scenario: Scenario, sensor: SensorConfig, parameter: str, value: Any
) -> CellSetup:
    """The set-up of a cell whose knob ``parameter`` is ``value`` (the rest at the base).

    Raises:
        ConfigError: ``value`` is not a valid value of the knob (key: the record field).
        ValueError: a value of the wrong type, or a scenario factor out of range.
    """
    knob = KNOBS[parameter]
    value = _as_kind(value, knob.value)
    base = identity_variation()
    if knob.kind == "windows":
        if parameter == "windows.length" and value < 2:
            raise ValueError(f"expected at least 2 frames per window, got {value}")
        if parameter == "windows.stride" and value < 1:
            raise ValueError(f"expected a stride of at least 1 frame, got {value}")
        key = "length" if parameter == "windows.length" else "stride"
        return CellSetup(base, sensor, **{key: value})
    if knob.kind == "sensor":
        part, _, name = parameter.removeprefix("sensor.").rpartition(".")
        if part == "visibility":
            return CellSetup(
                base, replace(sensor, visibility=replace(sensor.visibility, **{name: value}))
            )
        noise = sensor.noise
        which = part.removeprefix("noise.")
        record = replace(getattr(noise, which), **{name: value})
        label = f"{noise.name.removesuffix('+custom')}+custom"
        return CellSetup(base, replace(sensor, noise=replace(noise, name=label, **{which: record})))
    if value < 0:
        raise ValueError(f"expected a factor >= 0, got {value:g}")
    name = parameter.removeprefix("scenario.")
    if name != "standing_scale" and value <= 0:
        raise ValueError(f"expected a factor > 0, got {value:g}")
    changes = {f: value for f in SCENARIO_KNOBS[name][0]}
    if name == "standing_scale":
        changes["dropped"] = tuple(
            f.name for f in plan_scenario.formations if round(f.size * value) < 1
        )
    if name == "group_spacing":
        scaled_spacing(plan_scenario, value)
    variation = replace(base, **changes)
    apply_variation(
        plan_scenario, variation
    )  # checks every changed value against the scenario file's ranges
    return CellSetup(variation, sensor)
