from dataclasses import dataclass

import pytest

from evobrains.params import ConfigError, Derived, Interval, ListOf, Options, Params, param, whole


@dataclass(frozen=True)
class Demo(Params):
    size: float = param(5.0, Interval(float, 0, None, closed="neither"), "m")
    count: int = param(3, Interval(int, 1, 5), "")
    mode: str = param("a", Options(("a", "b")), "")
    pair: tuple = param((1, 2), ListOf(Interval(int, 0, None), length=2), "")

    def _check_fields(self):
        if self.count == 4 and self.mode == "b":
            self._fail("count", self.count, "not 4 when mode is 'b'")


def test_defaults_and_coercion():
    d = Demo.from_dict({"size": 2})
    assert d.size == 2.0 and isinstance(d.size, float)
    assert d.pair == (1, 2)


@pytest.mark.parametrize(
    "mapping, message",
    [
        ({"size": -1}, "w.size: got -1; allowed: a number > 0"),
        ({"count": 0}, "w.count: got 0; allowed: an integer in [1, 5]"),
        ({"count": 2.5}, "w.count: got 2.5; allowed: an integer in [1, 5]"),
        ({"count": True}, "w.count: got true; allowed: an integer in [1, 5]"),
        ({"mode": "c"}, "w.mode: got 'c'; allowed: one of 'a', 'b'"),
        ({"pair": [1]}, "w.pair: got [1]; allowed: a list of 2 items"),
        ({"count": 4, "mode": "b"}, "w.count: got 4; allowed: not 4 when mode is 'b'"),
        ({"sise": 1.0}, "w.sise: unknown key (did you mean 'size'?)"),
    ],
)
def test_errors_name_key_value_and_allowed(mapping, message):
    with pytest.raises(ConfigError) as e:
        Demo.from_dict(mapping, prefix="w.")
    assert str(e.value).startswith(message)
    assert "\n" not in str(e.value)


def test_nan_and_inf_rejected():
    for bad in (float("nan"), float("inf")):
        with pytest.raises(ConfigError, match="size"):
            Demo(size=bad)


def test_constructor_checks_too():
    with pytest.raises(ConfigError, match="count: got 9"):
        Demo(count=9)


@dataclass(frozen=True)
class Rates(Params):
    length: float = param(10.0, Interval(float, 0, None, closed="neither"), "s")
    period: float = param(0.5, Interval(float, 0, None, closed="neither"), "s")
    share: float = param(0.5, Interval(float, 0, 1), "")

    derived = (
        Derived(
            "steps",
            "length / period",
            ("length", "period"),
            lambda length, period: whole(length / period),
            Interval(int, 1, 100),
        ),
        Derived(
            "rows",
            "share * population",
            ("share", "population"),
            lambda share, population: whole(share * population),
            Interval(int, 1, None),
        ),
        Derived("odds", "share / (1 - share)", ("share",), lambda s: s / (1 - s), Interval(float)),
    )


@pytest.mark.parametrize(
    "mapping, message",
    [
        (
            {"length": 1e308, "period": 1e-10},
            "r.length, r.period: got length = 1e+308, period = 1e-10, so steps (length / period)"
            " = inf; allowed: values whose steps is an integer in [1, 100]",
        ),
        (
            {"length": 1e6},
            "r.length, r.period: got length = 1000000.0, period = 0.5, so steps (length / period)"
            " = 2000000; allowed: values whose steps is an integer in [1, 100]",
        ),
        (
            {"length": 1e200, "period": 1e-100},
            "r.length, r.period: got length = 1e+200, period = 1e-100, so steps (length / period)"
            " = 9.999999999999999e+299; allowed: values whose steps is an integer in [1, 100]",
        ),
        (
            {"share": 1.0},
            "r.share: got share = 1.0, so odds (share / (1 - share)) = undefined (float division"
            " by zero); allowed: values whose odds is a number",
        ),
    ],
)
def test_derived_quantities_are_bounded_with_a_generated_message(mapping, message):
    with pytest.raises(ConfigError) as e:
        Rates.from_dict(mapping, prefix="r.")
    assert str(e.value) == message


def test_a_derived_quantity_reading_an_outside_key_is_checked_when_given():
    r = Rates.from_dict({"share": 0.001}, prefix="r.")  # rows needs the population
    r.check_derived(population=5000)
    with pytest.raises(ConfigError) as e:
        r.check_derived(population=100)
    assert str(e.value) == (
        "r.share, population: got share = 0.001, population = 100, so rows (share * "
        "population) = 0; allowed: values whose rows is an integer >= 1"
    )


def test_whole_rounds_finite_values_only():
    assert whole(2.4) == 2 and isinstance(whole(2.6), int)
    assert whole(float("inf")) == float("inf")
    assert whole(float("nan")) != whole(float("nan"))
