"""The ``sim:`` data spec: simulated training windows made on the fly (no files).

A recipe's ``data.train`` or ``data.val`` entry (or ``groupdet eval --data``)::

    sim:NAMES[?KEY=VALUE&KEY=VALUE...]

``NAMES`` is a comma-separated list of shipped scenarios (``campus,plaza``; ``shipped``
stands for all of them) and of procedural scenario families
(:mod:`simcrowd.datasets.families`: ``family:crossing``, or the bare name where no shipped
scenario has it, ``passers_by``; ``families`` stands for all of them; a name that is both,
``crossing``, is refused: write ``scenario:crossing`` or ``family:crossing``); each scene draws
one of them uniformly. A shipped scenario is randomised (``randomize``); a family's
sample is drawn from the scene's generator (:func:`~simcrowd.datasets.families.sample_family`). The options (every
one may be left out):

==================  =========================  ===============================================
key                 default                    meaning
==================  =========================  ===============================================
``view``            ``world``                  ``world`` (meters, the ETH/UCY protocol's
                                               windows), ``camera`` (the scenario's camera,
                                               pixels, the JRDB-Act windows of the tracker's
                                               boxes) or ``both`` (each scene draws one)
``windows``         2000                       windows per epoch (validation: in all)
``per_scene``       4                          windows cut from one simulated scene (key
                                               frames ``every`` seconds apart)
``every``           2                          seconds between a scene's key frames
``warmup``          2                          seconds simulated before the first window
``randomize``       1                          domain randomisation strength in [0, 1]
                                               (:mod:`simcrowd.datasets.randomize`; 0: the
                                               scenario as it is)
``noise``           ``random+jrdb-like+harsh``  ``+``-joined choices, one drawn per scene:
                                               ``random`` (faults drawn from the ranges
                                               below), or a noise preset (``clean``,
                                               ``jrdb-like``, ``harsh``)
``miss``            ``0-0.5``                  box miss probability (range ``LO-HI`` or one
                                               value)
``burst``           ``0-0.5``                  probability a person loses a run of frames
``jitter``          ``0-0.3``                  box centre noise, fraction of box size
``fp``              ``0-10``                   false positives (ghosts per frame)
``switch``          ``0-1``                    identity switch probability per overlapping
                                               pair and frame
``gap``             ``0-15``                   the longest gap a track survives, frames
``fragment``        0.5                        probability that a ``random`` scene's tracker
                                               fragments at all (else ``gap`` is off)
``camera``          ``scenario``               the camera view's camera: ``scenario`` (the
                                               scenario's or family's, a 360-degree
                                               panorama) or ``pinhole`` (a level 70-degree
                                               pinhole camera in its place, where it stands;
                                               its windows carry its intrinsics)
``workers``         1                          processes (or Ray tasks) making the windows
``backend``         ``local``                  ``local`` or ``ray``
==================  =========================  ===============================================

``workers`` and ``backend`` change where the windows are made, never which: the same spec
and seed give the same windows bit for bit. The ranges are those of the default stress
plan's axes (``scenarios/stress/default.yaml``). A bad spec is refused when the recipe is
read (:class:`groupdet.errors.SpecError`, one line naming the key and what was expected).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from groupdet.errors import SpecError

__all__ = ["SimOptions", "parse_sim_options", "DEFAULTS", "RANGE_KEYS", "family_names"]

VIEWS = ("world", "camera", "both")
CAMERAS = ("scenario", "pinhole")
BACKENDS = ("local", "ray")
NOISE_CHOICES = ("random", "clean", "jrdb-like", "harsh")
#: The range options and the bounds each accepts.
RANGE_KEYS: dict[str, tuple[float, float]] = {
    "miss": (0.0, 1.0),
    "burst": (0.0, 1.0),
    "jitter": (0.0, 1.0),
    "fp": (0.0, 100.0),
    "switch": (0.0, 1.0),
    "gap": (0.0, 1000.0),
}
#: Every option's default, as text in the spec would give it.
DEFAULTS: dict[str, str] = {
    "view": "world",
    "windows": "2000",
    "per_scene": "4",
    "every": "2",
    "warmup": "2",
    "randomize": "1",
    "noise": "random+jrdb-like+harsh",
    "miss": "0-0.5",
    "burst": "0-0.5",
    "jitter": "0-0.3",
    "fp": "0-10",
    "switch": "0-1",
    "gap": "0-15",
    "fragment": "0.5",
    "camera": "scenario",
    "workers": "1",
    "backend": "local",
}
#: Options that change where windows are made, not which.
EXECUTION_KEYS = ("workers", "backend")


def family_names() -> tuple[str, ...]:
    """The procedural scenario families (:data:`simcrowd.datasets.families.FAMILY_NAMES`)."""
    from .families import FAMILY_NAMES

    return tuple(FAMILY_NAMES)


@dataclass(frozen=True)
class SimOptions:
    """A parsed ``sim:`` spec (see the module table).

    Attributes:
        names: shipped scenario names and ``family:NAME`` s, in the spec's order.
        view: ``world``, ``camera`` or ``both``.
        windows, per_scene: windows per epoch, windows per scene.
        every, warmup: seconds between key frames, seconds before the first window.
        randomize: the randomisation strength.
        noise: the noise choices.
        ranges: ``{key: (low, high)}`` of :data:`RANGE_KEYS`.
        fragment: probability a ``random`` scene fragments tracks.
        workers, backend: where the windows are made.
        camera: ``scenario`` or ``pinhole`` (the camera view's camera).
    """

    names: tuple[str, ...]
    view: str
    windows: int
    per_scene: int
    every: float
    warmup: float
    randomize: float
    noise: tuple[str, ...]
    ranges: tuple[tuple[str, tuple[float, float]], ...]
    fragment: float
    workers: int
    backend: str
    camera: str = "scenario"

    def range(self, key: str) -> tuple[float, float]:
        return dict(self.ranges)[key]

    def data_key(self) -> str:
        """The options that decide the windows (not ``workers`` / ``backend``), as text."""
        parts = [",".join(self.names), self.view, str(self.windows), str(self.per_scene)]
        parts += [repr(self.every), repr(self.warmup), repr(self.randomize), "+".join(self.noise)]
        parts += [f"{k}={lo!r}-{hi!r}" for k, (lo, hi) in self.ranges] + [repr(self.fragment)]
        if self.camera != "scenario":  # (keys from before the option read as they did)
            parts.append(f"camera={self.camera}")
        return "|".join(parts)


def _fail(spec: str, key: str, msg: str) -> SpecError:
    return SpecError(f"data spec {spec!r}: {key}: {msg}")


def _number(spec: str, key: str, text: str, lo: float, hi: float, kind=float) -> float:
    try:
        value = kind(text)
    except ValueError:
        what = "an integer" if kind is int else "a number"
        raise _fail(spec, key, f"expected {what} in [{lo:g}, {hi:g}], got {text!r}") from None
    if not (math.isfinite(value) and lo <= value <= hi):
        raise _fail(spec, key, f"expected a value in [{lo:g}, {hi:g}], got {text!r}")
    return value


def _range(spec: str, key: str, text: str) -> tuple[float, float]:
    lo_ok, hi_ok = RANGE_KEYS[key]
    low, sep, high = text.partition("-")
    if not sep:
        v = _number(spec, key, text, lo_ok, hi_ok)
        return (v, v)
    a = _number(spec, key, low, lo_ok, hi_ok)
    b = _number(spec, key, high, lo_ok, hi_ok)
    if b < a:
        raise _fail(spec, key, f"range {text!r} ends before it starts (expected LO-HI)")
    return (a, b)


def parse_sim_options(spec: str, rest: str) -> SimOptions:
    """Parse what follows ``sim:`` (see the module table).

    Raises:
        SpecError: an unknown name, key or value, naming it and what was expected.
    """
    from ..scenario.catalog import available_scenarios

    head, _, query = rest.partition("?")
    shipped = sorted(available_scenarios())
    families = family_names()
    names: list[str] = []

    def add(*more: str) -> None:
        names.extend(n for n in more if n not in names)

    for name in (n.strip() for n in head.split(",")):
        fam = name.removeprefix("family:")
        if name == "shipped":
            add(*shipped)
        elif name == "families" and families:
            add(*(f"family:{f}" for f in families))
        elif name.startswith("family:") and fam in families:
            add(name)
        elif name.startswith("scenario:") and name.removeprefix("scenario:") in shipped:
            add(name.removeprefix("scenario:"))
        elif name in shipped and name in families:
            raise _fail(
                spec,
                "scenarios",
                f"{name!r} is a shipped scenario and a scenario family; write "
                f"scenario:{name} for the scenario as shipped or family:{name} for the family",
            )
        elif name in shipped:
            add(name)
        elif name in families:
            add(f"family:{name}")
        else:
            groups = ["shipped", *shipped] + (["families", *families] if families else [])
            raise _fail(
                spec,
                "scenarios",
                f"unknown scenario or family {name!r}; expected some of {', '.join(groups)}",
            )
    values = dict(DEFAULTS)
    seen: set[str] = set()
    for item in query.split("&") if query else []:
        key, eq, value = item.partition("=")
        if not eq or not key:
            raise _fail(spec, item or "options", "expected KEY=VALUE after '?', joined by '&'")
        if key not in DEFAULTS:
            from groupdet.errors import did_you_mean

            raise _fail(spec, key, f"unknown option; {did_you_mean(key, DEFAULTS)}")
        if key in seen:
            raise _fail(spec, key, "given twice")
        seen.add(key)
        values[key] = value
    if values["view"] not in VIEWS:
        raise _fail(spec, "view", f"expected one of {', '.join(VIEWS)}, got {values['view']!r}")
    if values["camera"] not in CAMERAS:
        raise _fail(
            spec, "camera", f"expected one of {', '.join(CAMERAS)}, got {values['camera']!r}"
        )
    if values["backend"] not in BACKENDS:
        raise _fail(
            spec, "backend", f"expected one of {', '.join(BACKENDS)}, got {values['backend']!r}"
        )
    noise = tuple(values["noise"].split("+"))
    for n in noise:
        if n not in NOISE_CHOICES:
            raise _fail(
                spec,
                "noise",
                f"expected '+'-joined choices of {', '.join(NOISE_CHOICES)}, got {n!r}",
            )
    opts = SimOptions(
        names=tuple(names),
        view=values["view"],
        windows=int(_number(spec, "windows", values["windows"], 1, 10**7, int)),
        per_scene=int(_number(spec, "per_scene", values["per_scene"], 1, 1000, int)),
        every=_number(spec, "every", values["every"], 0.4, 60),
        warmup=_number(spec, "warmup", values["warmup"], 0, 600),
        randomize=_number(spec, "randomize", values["randomize"], 0, 1),
        noise=noise,
        ranges=tuple((k, _range(spec, k, values[k])) for k in RANGE_KEYS),
        fragment=_number(spec, "fragment", values["fragment"], 0, 1),
        workers=int(_number(spec, "workers", values["workers"], 1, 4096, int)),
        backend=values["backend"],
        camera=values["camera"],
    )
    if opts.backend == "ray":
        try:
            import ray  # noqa: F401
        except ImportError:
            raise _fail(spec, "backend", "ray needs Ray: pip install -e .[ray]") from None
    return opts
