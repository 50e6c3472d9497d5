"""groupdet.params: the value constraints every config and spec parameter is checked with."""

import math

from groupdet.params import Interval


def test_an_unbounded_number_is_a_finite_one():
    unbounded = Interval(float, None, None)
    assert str(unbounded) == "a finite number"
    assert unbounded.is_satisfied_by(-3.5) and unbounded.is_satisfied_by(7)
    for bad in (math.inf, -math.inf, math.nan, "1.0", True):
        assert not unbounded.is_satisfied_by(bad), bad


def test_a_bound_admits_the_infinity_beyond_it():
    assert Interval(float, 0, None).is_satisfied_by(math.inf)  # e.g. a scenario's stop time
    assert not Interval(float, 0, None).is_satisfied_by(-math.inf)
    assert Interval(float, None, 1).is_satisfied_by(-math.inf)
    assert not Interval(float, 0, 1).is_satisfied_by(math.inf)


def test_a_finite_interval_refuses_the_infinity_beyond_its_bound():
    positive = Interval(float, 0, None, closed="neither", finite=True)
    assert positive.is_satisfied_by(1e300) and not positive.is_satisfied_by(math.inf)
    assert not positive.is_satisfied_by(0.0) and str(positive) == "a finite number > 0"
    assert Interval(int, 1, None, finite=True).is_satisfied_by(10**30)
