"""Declarative parameter checks for configuration records.

In the spirit of scikit-learn's parameter constraints, a frozen dataclass states what each
field accepts, once, next to the fields::

    @dataclass(frozen=True)
    class LossConfig(Validated):
        bce: float = 0.1
        alpha: float = 1.0

        constraints: ClassVar = {
            "bce": [Interval(float, 0, None)],
            "alpha": [Interval(float, 0, None)],
        }

and :class:`Validated` checks them after construction, raising :class:`ConfigError`
(``"LossConfig.bce: expected a number >= 0, got -1"``). :func:`check_keys` rejects
unknown keys of a mapping with a "did you mean" hint, and :func:`from_mapping` builds a
record from a mapping (a scenario section, a checkpoint's stored config) with both checks;
:func:`value_from_text` reads a value written as text (``baseline:proximity?threshold=1.8``)
the way a field's constraints say.
This module imports nothing beyond the standard library.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import fields, is_dataclass
from typing import Any, ClassVar, TypeVar

from .errors import ConfigError, did_you_mean

__all__ = [
    "Interval",
    "Options",
    "Satisfies",
    "BOOLEAN",
    "STRING",
    "check_value",
    "value_from_text",
    "check_params",
    "check_keys",
    "from_mapping",
    "Validated",
]

T = TypeVar("T")


def _is_int(v: Any) -> bool:
    return isinstance(v, int) and not isinstance(v, bool)


def _is_real(v: Any) -> bool:
    return isinstance(v, (int, float)) and not isinstance(v, bool)


class Interval:
    """Numbers of one kind in a range.

    Args:
        kind: ``int`` (integers only) or ``float`` (any real number, ints included; NaN is
            never accepted).
        low, high: bounds, ``None`` for unbounded. With neither bound the interval holds the
            finite numbers only; with one, the infinity on its open side belongs to it
            (``Interval(float, 0, None)`` admits ``inf``).
        closed: which bounds belong to the interval: ``"both"``, ``"left"``, ``"right"``
            or ``"neither"``.
        finite: refuse the infinities whatever the bounds (a physical quantity such as a
            focal length or a height, where ``inf`` would only break the arithmetic).
    """

    def __init__(
        self,
        kind: type,
        low: float | None,
        high: float | None,
        closed: str = "both",
        finite: bool = False,
    ):
        if kind not in (int, float):
            raise TypeError(f"Interval kind: expected int or float, got {kind!r}")
        if closed not in ("both", "left", "right", "neither"):
            raise ValueError(
                f"Interval closed: expected both, left, right or neither, got {closed!r}"
            )
        self.kind, self.low, self.high, self.closed = kind, low, high, closed
        self.finite = bool(finite)

    def is_satisfied_by(self, value: Any) -> bool:
        if not (_is_int(value) if self.kind is int else _is_real(value)):
            return False
        if isinstance(value, float) and math.isnan(value):
            return False
        if (self.finite or (self.low is None and self.high is None)) and not math.isfinite(value):
            return False  # unbounded: any finite number (a bound admits the infinity beyond it)
        lo_in = self.closed in ("both", "left")
        hi_in = self.closed in ("both", "right")
        if self.low is not None and (value < self.low or (value == self.low and not lo_in)):
            return False
        if self.high is not None and (value > self.high or (value == self.high and not hi_in)):
            return False
        return True

    def __str__(self) -> str:
        what = (
            "an integer" if self.kind is int else "a finite number" if self.finite else "a number"
        )
        lo_in = self.closed in ("both", "left")
        hi_in = self.closed in ("both", "right")
        if self.low is not None and self.high is not None:
            return (
                f"{what} in {'[' if lo_in else '('}{self.low}, {self.high}{']' if hi_in else ')'}"
            )
        if self.low is not None:
            return f"{what} {'>=' if lo_in else '>'} {self.low}"
        if self.high is not None:
            return f"{what} {'<=' if hi_in else '<'} {self.high}"
        return f"{what}" if self.kind is int else "a finite number"


class Options:
    """One of a fixed set of values (compared with ``==``; ``True`` is not ``1`` here)."""

    def __init__(self, *values: Any):
        self.values = tuple(values)

    def is_satisfied_by(self, value: Any) -> bool:
        return any(type(value) is type(v) and value == v for v in self.values)

    def __str__(self) -> str:
        return "one of " + ", ".join(repr(v) for v in self.values)


class Satisfies:
    """Any value for which ``predicate(value)`` is true; ``description`` says what that is."""

    def __init__(self, predicate: Callable[[Any], bool], description: str):
        self.predicate, self.description = predicate, description

    def is_satisfied_by(self, value: Any) -> bool:
        try:
            return bool(self.predicate(value))
        except (TypeError, ValueError):
            return False

    def __str__(self) -> str:
        return self.description


#: True or False (not 0 or 1).
BOOLEAN = Satisfies(lambda v: isinstance(v, bool), "true or false")
#: Any string.
STRING = Satisfies(lambda v: isinstance(v, str), "a string")

Constraint = Any  # Interval | Options | Satisfies | None (None: the value may be None)


def _describe(constraints: Sequence[Constraint]) -> str:
    parts = ["None" if c is None else str(c) for c in constraints]
    return " or ".join(parts)


def check_value(value: Any, constraints: Sequence[Constraint], key: str) -> None:
    """Raise :class:`ConfigError` at ``key`` unless ``value`` satisfies one constraint."""
    for c in constraints:
        if c is None:
            if value is None:
                return
        elif c.is_satisfied_by(value):
            return
    raise ConfigError(key, f"expected {_describe(constraints)}, got {value!r}")


def _from_text(text: str, constraint: Constraint) -> tuple[bool, Any]:
    """``(True, value)`` if ``text`` reads as a value of the kind ``constraint`` takes."""
    low = text.strip().lower()
    if constraint is None:
        return (low == "none", None)
    if constraint is BOOLEAN:
        return (low in ("true", "false", "1", "0"), low in ("true", "1"))
    if constraint is STRING:
        return (True, text)
    if isinstance(constraint, Interval):
        try:
            return (True, constraint.kind(text))
        except ValueError:
            return (False, None)
    if isinstance(constraint, Options):
        for v in constraint.values:
            if str(v) == text:
                return (True, v)
        return (False, None)
    return (False, None)


def value_from_text(text: str, constraints: Sequence[Constraint], key: str) -> Any:
    """Read ``text`` as the value that ``constraints`` (a field's list) describe, and check it.

    Each constraint in order says how to read text: ``None`` is the word ``none``,
    :data:`BOOLEAN` ``true``/``false``/``1``/``0``, an :class:`Interval` its ``int`` or
    ``float``, :class:`Options` one of its values as written; the first reading that
    satisfies its constraint is returned (``"2"`` for ``Interval(float, ...)`` is ``2.0``).

    Raises:
        ConfigError: at ``key``: no constraint reads ``text``, or the value read satisfies
            none of them (the message names the expected values, as :func:`check_value`).
    """
    readings = [v for ok, v in (_from_text(text, c) for c in constraints) if ok]
    for value in readings:
        for c in constraints:
            if (value is None and c is None) or (c is not None and c.is_satisfied_by(value)):
                return value
    if readings:
        check_value(readings[0], constraints, key)
    raise ConfigError(key, f"expected {_describe(constraints)}, got {text!r}")


def check_params(
    obj: Any, constraints: Mapping[str, Sequence[Constraint]], where: str = ""
) -> None:
    """Check every constrained field of ``obj`` (a dataclass instance or a mapping).

    Raises:
        ConfigError: at ``<where>.<field>`` for the first field (in ``constraints`` order)
            that satisfies none of its constraints.
    """
    get = obj.get if isinstance(obj, Mapping) else (lambda name: getattr(obj, name))
    for name, cs in constraints.items():
        check_value(get(name), cs, f"{where}.{name}" if where else name)


def check_keys(data: Mapping[str, Any], allowed: Iterable[str], where: str = "") -> None:
    """Raise an unknown-key :class:`ConfigError` for the first key of ``data`` (in its
    order) that is not in ``allowed``, with a "did you mean" hint."""
    allowed = list(allowed)
    for key in data:
        if key not in allowed:
            hint = did_you_mean(key, allowed)
            raise ConfigError(
                f"{where}.{key}" if where else str(key),
                f"unknown key '{key}'; {hint}",
                unknown_key=True,
            )


def from_mapping(cls: type[T], data: Any, where: str = "") -> T:
    """Build the dataclass ``cls`` from a mapping of its field names.

    Raises:
        ConfigError: ``data`` is not a mapping, has an unknown key, or a value fails the
            record's own checks; the key path starts with ``where``.
    """
    if not is_dataclass(cls):
        raise TypeError(f"from_mapping: {cls!r} is not a dataclass")
    if not isinstance(data, Mapping):
        raise ConfigError(
            where, f"expected a mapping of {cls.__name__} fields, got {type(data).__name__}"
        )
    check_keys(data, [f.name for f in fields(cls) if f.init], where)
    try:
        return cls(**dict(data))
    except ConfigError as exc:
        # Validated records name themselves ("LossConfig.x"); inside a file the key path counts.
        key = exc.key.split(".", 1)[1] if exc.key.startswith(cls.__name__ + ".") else exc.key
        raise ConfigError(key, exc.message, exc.unknown_key).within(where) from None


class Validated:
    """Mixin for frozen dataclasses: ``constraints`` (a class attribute mapping field names
    to lists of constraints) is checked after construction; errors read
    ``"<ClassName>.<field>: expected ..., got ..."``. A subclass that needs checks across
    fields overrides :meth:`check` and calls ``super().check()`` first."""

    constraints: ClassVar[Mapping[str, Sequence[Constraint]]] = {}

    def __post_init__(self) -> None:
        self.check()

    def check(self) -> None:
        check_params(self, type(self).constraints, type(self).__name__)
