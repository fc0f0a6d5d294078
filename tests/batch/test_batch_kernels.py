"""The kernels' building blocks: 1-ulp elementary functions, block grouping, kernel variants."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from ringnav.batch import has_numba
from ringnav.batch import layout as L
from ringnav.batch.block import LANES, block_plan
from ringnav.batch.scalar import fast_atan2, fast_sincos, fast_wrap
from ringnav.core.angles import wrap
from ringnav.core.fastmath import lanes_atan2
from ringnav.scenarios import load_scenario
from ringnav.scenarios.pack import pack

finite = st.floats(-1e3, 1e3, allow_nan=False, allow_infinity=False)


def _ulps(a: float, b: float) -> float:
    return abs(a - b) / math.ulp(max(abs(b), 1e-300))


@given(finite)
def test_fast_sincos_within_one_ulp(x: float) -> None:
    s, c = fast_sincos(x)
    assert _ulps(s, math.sin(x)) <= 1.0 or abs(s - math.sin(x)) < 1e-300
    assert _ulps(c, math.cos(x)) <= 1.0 or abs(c - math.cos(x)) < 1e-300


@given(finite, finite)
def test_fast_atan2_within_one_ulp(y: float, x: float) -> None:
    got, want = fast_atan2(y, x), math.atan2(y, x)
    assert got == want or _ulps(got, want) <= 1.0


def test_fast_atan2_axes() -> None:
    for y, x in [(0.0, 1.0), (1.0, 0.0), (-1.0, 0.0), (0.0, -1.0), (-0.0, -1.0), (0.0, 0.0)]:
        assert fast_atan2(y, x) == math.atan2(y, x)


# Around every edge of the reduction: |y / x| near 0.66 and tan(3 pi / 8), and the axes.
_EDGES = [0.66, math.nextafter(0.66, 1.0), 2.414213562373095, 2.4142135623730954, 1.0, 0.0]


@given(finite, finite)
def test_lanes_atan2_is_fast_atan2_bit_for_bit(y: float, x: float) -> None:
    # The block kernel's atan2 (one division for the three branches) must not change a bit.
    assert math.copysign(1.0, lanes_atan2(y, x)) == math.copysign(1.0, fast_atan2(y, x))
    assert lanes_atan2(y, x) == fast_atan2(y, x)


def test_lanes_atan2_edges_and_axes() -> None:
    for a in _EDGES:
        for sy in (1.0, -1.0, 0.0, -0.0):
            for x in (1.0, -1.0, 0.0, -0.0, 3.7, -1e-3):
                y = sy * a * abs(x) if x != 0.0 else sy
                got, want = lanes_atan2(y, x), fast_atan2(y, x)
                assert got == want, (y, x)
                assert math.copysign(1.0, got) == math.copysign(1.0, want), (y, x)


@given(st.floats(-20, 20, allow_nan=False))
def test_fast_wrap_matches_wrap(a: float) -> None:
    assert fast_wrap(a) == pytest.approx(float(wrap(a)), abs=1e-15)
    assert -math.pi < fast_wrap(a) <= math.pi


def test_block_plan_groups_by_kind_and_pads() -> None:
    base = load_scenario("fig2")
    kinds = np.array(["vdp", "circle"] * 10, dtype=object)
    inputs = pack(base, {"reference.kind": kinds})
    blocks, counts = block_plan(inputs.params, inputs.valid)
    assert blocks.shape[1] == LANES
    assert int(counts.sum()) == 20
    for b, n in zip(blocks, counts, strict=True):
        ref = inputs.params[b[:n], L.REF_KIND]
        assert np.all(ref == ref[0])
        assert np.all(b[n:] == b[n - 1])
    covered = np.concatenate([b[:n] for b, n in zip(blocks, counts, strict=True)])
    assert sorted(covered.tolist()) == list(range(20))


@pytest.mark.skipif(not has_numba(), reason="numba not installed")
@settings(max_examples=5, deadline=None)
@given(st.integers(1, 3 * LANES))
def test_block_kernel_equals_member_kernel(n: int) -> None:
    from ringnav.batch import kernel_numba

    rng = np.random.default_rng(n)
    base = load_scenario("fig3", ["sim.t_final=0.4"])
    x = rng.uniform(-3, 3, n)
    cols = {
        "robot.x0": x,
        "robot.y0": rng.uniform(-3, 3, n),
        "reference.x0": x + 0.2,
        "reference.kind": rng.choice(["vdp", "circle"], n).astype(object),
        "controller.sign": rng.choice(["explicit", "implicit", "saturation"], n).astype(object),
        "disturbance.kind": rng.choice(["none", "sinusoid", "random"], n).astype(object),
    }
    i = pack(base, cols)
    c = i.config
    out = []
    for kernel in ("block", "member"):
        M, F = np.full((n, L.N_METRICS), np.nan), np.zeros((n, L.N_FINAL))
        kernel_numba.run_compiled(
            i.params, i.q0, i.s0, i.table, i.table_start, i.table_len, i.valid,
            c.n_steps, c.dt, c.substeps, c.divergence_radius, M, F, kernel=kernel,
        )  # fmt: skip
        out.append((M, F))
    np.testing.assert_allclose(out[0][0], out[1][0], rtol=0, atol=1e-12)
    np.testing.assert_allclose(out[0][1], out[1][1], rtol=0, atol=1e-12)


BACKENDS = [
    "numpy",
    "python",
    pytest.param("numba", marks=pytest.mark.skipif(not has_numba(), reason="numba not installed")),
]


@pytest.mark.parametrize("backend", BACKENDS)
def test_input_limits_in_the_packed_row(backend: str) -> None:
    """No scenario key sets input limits on the ideal plant; packed by hand, every
    backend applies them (the member kernels) as the numpy kernel does."""
    from dataclasses import replace

    from ringnav.batch import simulate_batch

    base = load_scenario("fig2", ["sim.t_final=1"])
    x = np.array([-1.0, 0.5, 2.0, 3.0])
    free = pack(base, {"robot.x0": x, "reference.x0": x + 0.3})
    p = free.params.copy()
    p[:, L.LIM_V] = [1.0, 0.0, 0.9, 1.5]
    p[:, L.LIM_W] = [2.0, 1.5, 0.0, 3.0]
    p[:, L.LIM_WHEEL] = [0.0, 0.0, 12.0, 15.0]
    p[:, L.LIM_HALF], p[:, L.LIM_RADIUS] = 0.1, 0.066
    limited = replace(free, params=p)
    want = simulate_batch(limited, backend="numpy")
    got = simulate_batch(limited, backend=backend)
    np.testing.assert_allclose(got.metrics, want.metrics, rtol=0, atol=1e-12)
    np.testing.assert_allclose(got.final, want.final, rtol=0, atol=1e-12)
    peak_v = got.column("peak_abs_v")
    assert np.all(peak_v[[0, 2, 3]] <= p[[0, 2, 3], L.LIM_V])
    assert np.all(got.column("peak_abs_omega")[[0, 1, 3]] <= p[[0, 1, 3], L.LIM_W])
    assert np.all(peak_v < simulate_batch(free, backend="numpy").column("peak_abs_v"))
