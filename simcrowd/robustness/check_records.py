"""The records of a check suite (:mod:`simcrowd.robustness.checks` reads them from a file,
:mod:`simcrowd.robustness.check_run` runs them): who a criterion looks at, dropped boxes,
criteria, checks, suites and results, and the errors of a suite file. Times are seconds,
shares fractions in [0, 1]."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field

from groupdet.errors import did_you_mean

from ..errors import ScenarioError, SimcrowdError
from ..scenario import Scenario

__all__ = [
    "CRITERIA",
    "CheckSuiteError",
    "CheckNotFoundError",
    "People",
    "Drop",
    "Criterion",
    "Check",
    "CheckSuite",
    "CheckResult",
]

#: Criterion kinds and the keys each takes (True: required).
CRITERIA: dict[str, dict[str, bool]] = {
    "together": {"kind": True, "people": True, "min_share": True},
    "apart": {"kind": True, "between": True, "min_share": True},
    "relabel": {"kind": True, "people": True, "max_delay": True},
}
_ROLE_WORDS = ("all", "grouped", "alone")
_ROLE_KEYS = ("source", "formation")
_MARGIN = 0.3  # m: a source's people first appear inside its area, moved a little


class CheckSuiteError(ScenarioError):
    """A check suite file is invalid: ``FILE:LINE: checks[i].key.path: message`` (the
    attributes of :class:`~simcrowd.errors.ScenarioError`)."""


class CheckNotFoundError(SimcrowdError, FileNotFoundError):
    """Neither a suite file nor a shipped suite's name; the message lists the shipped ones."""


@dataclass(frozen=True)
class People:
    """Who a criterion looks at: ``role`` ``"all"``, ``"grouped"``, ``"alone"``,
    ``"source"`` or ``"formation"`` (then ``name`` is the source's or formation's name)."""

    role: str
    name: str = ""

    def __str__(self) -> str:
        return f"{self.role} {self.name}" if self.name else self.role


@dataclass(frozen=True)
class Drop:
    """Remove ``fraction`` (in [0, 1)) of the boxes of ``people`` (each box independently,
    seeded by the check's seed) before the windows are built."""

    fraction: float
    people: People


@dataclass(frozen=True)
class Criterion:
    """What must hold (see the module docstring): ``kind`` one of :data:`CRITERIA`;
    ``people`` (together, relabel) or ``between`` (apart: two selections); ``threshold``:
    ``min_share`` in [0, 1] (together, apart) or ``max_delay`` in seconds (relabel)."""

    kind: str
    threshold: float
    people: People | None = None
    between: tuple[People, People] | None = None

    def describe(self) -> str:
        """One line, e.g. ``"share together >= 0.80"``."""
        if self.kind == "relabel":
            return f"delay <= {self.threshold:g} s"
        what = "together" if self.kind == "together" else "apart"
        return f"share {what} >= {self.threshold:.2f}"


@dataclass(frozen=True)
class Check:
    """One named situation and its criterion (times in seconds).

    Attributes:
        name, description: free text; ``name`` is unique in its suite.
        scenario: the validated scenario.
        duration: seconds to simulate; seed: the world's and the sensor's seed.
        noise: a noise preset name; boxes: ``"gt"`` or ``"detections"``.
        drop: boxes removed before the windows are built, or None.
        window_from, window_to: key frames with time in ``[window_from, window_to]``.
        criterion: what must hold.
        file, line: where the check is written.
    """

    name: str
    description: str
    scenario: Scenario = field(repr=False)
    duration: float
    seed: int
    noise: str
    boxes: str
    drop: Drop | None
    window_from: float
    window_to: float
    criterion: Criterion
    file: str = ""
    line: int | None = None


@dataclass(frozen=True)
class CheckSuite:
    """A suite file's checks, in file order."""

    name: str
    path: str
    checks: tuple[Check, ...]

    def select(self, names: Sequence[str]) -> list[Check]:
        """The checks named, in ``names`` order.

        Raises:
            CheckSuiteError: a name the suite does not hold (with a "did you mean").
        """
        by_name = {c.name: c for c in self.checks}
        out = []
        for n in names:
            if n not in by_name:
                raise CheckSuiteError(
                    self.path,
                    None,
                    "",
                    f"no check named '{n}'; {did_you_mean(n, by_name, 'the suite holds')}",
                )
            out.append(by_name[n])
        return out


@dataclass(frozen=True)
class CheckResult:
    """The outcome of one check for one grouper.

    Attributes:
        passed: whether the criterion holds.
        value: the measured value (a share in [0, 1], or a delay in seconds; ``inf`` when a
            leaver is never relabelled; NaN when no window could be judged).
        threshold: the criterion's threshold.
        message: one line saying what was measured, e.g. ``"together in 9 of 11 windows"``.
        check, model: the check's name and the grouper's name.
        criterion: the criterion, as text (:meth:`Criterion.describe`).
        windows: the number of windows judged.
    """

    passed: bool
    value: float
    threshold: float
    message: str
    check: str = ""
    model: str = ""
    criterion: str = ""
    windows: int = 0

    def __bool__(self) -> bool:
        return self.passed
