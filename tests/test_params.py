from dataclasses import dataclass

import pytest

from evobrains.params import ConfigError, Interval, ListOf, Options, Params, param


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
