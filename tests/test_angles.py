import numpy as np
from hypothesis import given
from hypothesis import strategies as st

from ringnav.core.angles import nearest_turn, wrap

angles = st.floats(min_value=-1e6, max_value=1e6, allow_nan=False)


@given(angles)
def test_wrap_lands_in_half_open_interval(a: float) -> None:
    w = float(wrap(a))
    assert -np.pi < w <= np.pi
    # same angle on the circle
    assert abs(np.sin(w) - np.sin(a)) < 1e-9 * max(1.0, abs(a))
    assert abs(np.cos(w) - np.cos(a)) < 1e-9 * max(1.0, abs(a))


def test_wrap_is_unique_at_pi() -> None:
    assert float(wrap(np.pi)) == np.pi
    assert float(wrap(-np.pi)) == np.pi
    assert float(wrap(3 * np.pi)) == np.pi


@given(angles, st.floats(min_value=-3.0, max_value=3.0))
def test_nearest_turn_tracks_previous(prev: float, step: float) -> None:
    target = prev + step
    out = float(nearest_turn(wrap(target), prev))
    assert abs(out - target) < 1e-6 * max(1.0, abs(prev))
