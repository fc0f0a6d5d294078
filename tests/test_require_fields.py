"""The shared field checks: core.errors.require_fields, scenarios.fields.values_of, keys' rows."""

from __future__ import annotations

from dataclasses import dataclass
from types import SimpleNamespace

import pytest

from ringnav.core.errors import ConfigError, require_fields
from ringnav.scenarios.fields import values_of
from ringnav.scenarios.keys import to_poses, to_schedule


@dataclass(frozen=True, slots=True, kw_only=True)
class _Params:
    rate: float = 1.0
    noise: float = 0.0
    limit: float | None = None
    offset: float = 0.0

    def __post_init__(self) -> None:
        require_fields(
            self,
            positive=("rate", "limit"),
            nonnegative=("noise",),
            finite=("offset",),
            optional=("limit",),
        )


def test_each_rule_names_the_field_the_value_and_the_range() -> None:
    with pytest.raises(ConfigError, match=r"^rate: must be > 0, got 0$"):
        _Params(rate=0)
    with pytest.raises(ConfigError, match=r"^noise: must be >= 0, got -0.5$"):
        _Params(noise=-0.5)
    with pytest.raises(ConfigError, match=r"^offset: must be finite, got inf$"):
        _Params(offset=float("inf"))
    with pytest.raises(ConfigError, match=r"^limit: must be a number, got 'x'$"):
        _Params(limit="x")  # type: ignore[arg-type]


def test_optional_field_may_be_none_but_not_out_of_range() -> None:
    assert _Params(limit=None).limit is None
    with pytest.raises(ConfigError, match=r"^limit: must be > 0, got -1$"):
        _Params(limit=-1)


def test_first_failing_field_in_declaration_order() -> None:
    # noise is declared before limit and offset: its error is the one raised
    with pytest.raises(ConfigError, match=r"^noise:"):
        _Params(noise=-1, limit=-1, offset=float("nan"))


def test_a_name_that_is_not_a_field_is_a_programming_error() -> None:
    @dataclass(frozen=True)
    class Wrong:
        a: float = 1.0

        def __post_init__(self) -> None:
            require_fields(self, positive=("a", "b"))

    with pytest.raises(TypeError, match="no fields"):
        Wrong()


def test_values_of_copies_named_attributes_with_a_source_prefix() -> None:
    src = SimpleNamespace(gyro_rate=200.0, gyro_bias=0.1, dt=0.01)
    assert values_of(src, ("dt",)) == {"dt": 0.01}
    assert values_of(src, ("rate", "bias"), prefix="gyro_") == {"rate": 200.0, "bias": 0.1}
    assert list(values_of(src, ("bias", "rate"), prefix="gyro_")) == ["bias", "rate"]


def test_row_lists_keep_their_messages() -> None:
    assert to_schedule("maneuver.lanes", [[10, 2.5], [30, "2"]]) == ((10.0, 2.5), (30.0, 2.0))
    with pytest.raises(ConfigError, match=r"\[time, value\] pairs, got \[\[1, 2, 3\]\]$"):
        to_schedule("maneuver.lanes", [[1, 2, 3]])  # names the whole list
    assert to_poses("fleet.starts", [[3, 0, 0]]) == ((3.0, 0.0, 0.0),)
    with pytest.raises(ConfigError, match=r"\[x, y, theta\] poses, got \[1, 2\]$"):
        to_poses("fleet.starts", [[3, 0, 0], [1, 2]])  # names the bad row
    with pytest.raises(ConfigError, match=r"^fleet.starts: must be a list of"):
        to_poses("fleet.starts", 3)
