"""One formula, two bindings: numpy (arrays) and the scalar functions the kernels compile."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from ringnav.controllers.errors import tracking_errors
from ringnav.controllers.law import SIGN_CODES, sliding_mode_inputs
from ringnav.core.elementary import SCALAR, rebind, sin
from ringnav.references.circle import circle_signals
from ringnav.references.vdp import vdp_signals

coord = st.floats(-5.0, 5.0)
angle = st.floats(-math.pi, math.pi)
positive = st.floats(0.1, 5.0)


def _close(a: tuple[float, ...], b: tuple[float, ...]) -> None:
    np.testing.assert_allclose(
        np.asarray(a, dtype=float), np.asarray(b, dtype=float), rtol=1e-13, atol=1e-13
    )


def test_rebind_reaches_nested_code_and_leaves_the_original() -> None:
    def f(xs: list[float]) -> list[float]:
        return [sin(x) for x in xs]

    assert isinstance(f([0.5])[0], np.floating)
    assert type(rebind(f, SCALAR)([0.5])[0]) is float


@settings(max_examples=100, deadline=None)
@given(coord, coord, coord, coord, positive, positive, positive, st.sampled_from([1.0, -1.0]))
def test_vdp_signals_scalar_binding_equals_numpy(x, y, cx, cy, mu, eps, rho, s) -> None:  # type: ignore[no-untyped-def]
    if math.hypot(x - cx, y - cy) < 1e-3:
        return
    _close(rebind(vdp_signals, SCALAR)(x, y, cx, cy, mu, eps, rho, s),
           vdp_signals(x, y, cx, cy, mu, eps, rho, s))  # fmt: skip


@settings(max_examples=100, deadline=None)
@given(angle, coord, coord, positive, positive, st.sampled_from([1.0, -1.0]))
def test_circle_signals_scalar_binding_equals_numpy(phi, cx, cy, rho, rate, s) -> None:  # type: ignore[no-untyped-def]
    a = rebind(circle_signals, SCALAR)(phi, cx, cy, rho, rate, s)
    b = circle_signals(phi, cx, cy, rho, rate, s)
    _close(a[:2] + a[3:], b[:2] + b[3:])
    assert abs(np.angle(np.exp(1j * (a[2] - b[2])))) < 1e-13


@settings(max_examples=100, deadline=None)
@given(coord, coord, angle, coord, coord, angle, st.sampled_from(sorted(SIGN_CODES)))
def test_law_scalar_binding_equals_numpy(x, y, th, xr, yr, thr, mode) -> None:  # type: ignore[no-untyped-def]
    e = tracking_errors(x, y, th, xr, yr, thr)
    es = rebind(tracking_errors, SCALAR)(x, y, th, xr, yr, thr)
    _close(es[:2], e[:2])
    assert abs(np.angle(np.exp(1j * (es[2] - e[2])))) < 1e-13
    args = (*e, 1.5, -0.7, 0.8, 2.0, 12.5, 2.5, SIGN_CODES[mode], 0.01, 1e-3)
    _close(rebind(sliding_mode_inputs, SCALAR)(*args), sliding_mode_inputs(*args))


@pytest.mark.parametrize("mode", sorted(SIGN_CODES))
def test_law_on_arrays_is_the_law_on_each_element(mode: str) -> None:
    rng = np.random.default_rng(3)
    e1, e2, e3 = rng.normal(size=(3, 50)) * 0.01
    out = sliding_mode_inputs(
        e1, e2, e3, 1.5, -0.7, 0.8, 2.0, 12.5, 2.5, SIGN_CODES[mode], 0.01, 1e-3
    )
    for i in range(50):
        one = sliding_mode_inputs(
            e1[i], e2[i], e3[i], 1.5, -0.7, 0.8, 2.0, 12.5, 2.5, SIGN_CODES[mode], 0.01, 1e-3
        )
        assert (out[0][i], out[1][i]) == (one[0], one[1])
