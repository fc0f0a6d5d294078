"""One accuracy contract for every backend (docs/BATCH.md, Limits).

The compiled kernels' sin/cos (:mod:`ringnav.core.fastmath`) is accurate only below
:data:`~ringnav.core.fastmath.ARGUMENT_BOUND`; every engine marks a run diverged once
its speed or the heading's reach over a control period, ``|theta| + dt |omega|``,
leaves that range, so that all backends agree on each member's status, at any gain.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from ringnav.batch import STATUS_DIVERGED, STATUS_OK, has_numba, simulate_batch
from ringnav.batch.closed_loop import healthy
from ringnav.core.fastmath import ARGUMENT_BOUND, fast_sincos
from ringnav.dispatch import simulate
from ringnav.scenarios.build import build_loop, build_sim
from ringnav.scenarios.loader import load_scenario
from ringnav.scenarios.pack import pack_scenarios

BACKENDS = ["numpy", "python", *(["numba"] if has_numba() else [])]
#: Gains that keep the sampled loop stable (gain x period < 1), or so large
#: that the bound is crossed at the first samples on every backend. In between
#: (a gain of 1e3 at dt = 2 ms, a sign gain of 3e4) the sampled loop is unstable
#: or chaotic: backends one ulp apart then reach the bound at different samples,
#: and no accuracy contract short of bitwise-equal arithmetic can make them agree.
GAINS = st.sampled_from([1e-200, 1e-3, 0.8, 2.0, 12.5, 1e12, 1e200])
DT = st.sampled_from([0.001, 0.002, 0.005, 0.01, 0.02])  # each divides t_final


def _scenario(k: tuple[float, float, float, float], start: tuple[float, float, float], dt: float):  # type: ignore[no-untyped-def]
    k1, k2, k3, ks = k
    x0, y0, th0 = start
    sets = [f"controller.k1={k1!r}", f"controller.k2={k2!r}", f"controller.k3={k3!r}"]
    sets += [f"controller.ks={ks!r}", f"robot.x0={x0!r}", f"robot.y0={y0!r}"]
    sets += [f"robot.theta0={th0!r}", "sim.t_final=0.1", f"sim.dt={dt!r}", f"sim.max_step={dt!r}"]
    return load_scenario("fig2", sets)


def test_fast_sincos_is_accurate_below_the_bound() -> None:
    for x in np.linspace(-ARGUMENT_BOUND, ARGUMENT_BOUND, 2001):
        s, c = fast_sincos(float(x))
        assert abs(s - math.sin(x)) <= 4e-16, x
        assert abs(c - math.cos(x)) <= 4e-16, x


def test_healthy_refuses_arguments_beyond_the_bound() -> None:
    ok = (0.0, 0.0, 0.0, 1.0, 1.0, 0.0, 0.0, 1e6, 1e-3)
    assert healthy(*ok)
    big = 1.5 * ARGUMENT_BOUND
    for i, value in ((2, big), (2, -big), (3, big), (3, -big), (4, big / 1e-3), (4, -big / 1e-3)):
        args = list(ok)
        args[i] = value
        assert not healthy(*args), (i, value)
    # The heading's reach over one period counts, not omega alone.
    assert healthy(0.0, 0.0, 3.0, 1.0, 0.9 * ARGUMENT_BOUND, 0.0, 0.0, 1e6, 1.0)
    assert not healthy(0.0, 0.0, 3.0, 1.0, 0.9 * ARGUMENT_BOUND, 0.0, 0.0, 1e6, 2.0)


@pytest.mark.parametrize("engine", ["numpy", "auto"])
def test_k3_1e200_is_diverged_everywhere(engine: str) -> None:
    sc = _scenario((0.8, 2.0, 1e200, 2.5), (-3.1, 0.27, math.pi / 4), 0.001)
    with np.errstate(all="ignore"):
        assert simulate(build_loop(sc), build_sim(sc), engine=engine).status == "diverged"
    for backend in BACKENDS:
        with np.errstate(all="ignore"):
            status = simulate_batch(pack_scenarios([sc]), backend=backend).status[0]
        assert status == STATUS_DIVERGED, backend


@settings(max_examples=100, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(
    gains=st.lists(st.tuples(GAINS, GAINS, GAINS, GAINS), min_size=1, max_size=3),
    starts=st.lists(
        st.tuples(st.floats(-4.0, 4.0), st.floats(-4.0, 4.0), st.floats(-math.pi, math.pi)),
        min_size=3,
        max_size=3,
    ),
    dt=DT,
)
def test_every_backend_gives_each_member_the_same_status(gains, starts, dt) -> None:  # type: ignore[no-untyped-def]
    scenarios = [_scenario(k, q, dt) for k, q in zip(gains, starts, strict=False)]
    want = []
    for sc in scenarios:
        loop, config = build_loop(sc), build_sim(sc)
        with np.errstate(all="ignore"):
            a = simulate(loop, config, engine="numpy").status
            b = simulate(loop, config).status
        assert a == b, (sc, a, b)
        want.append(STATUS_OK if a == "ok" else STATUS_DIVERGED)
    inputs = pack_scenarios(scenarios)
    for backend in BACKENDS:
        with np.errstate(all="ignore"):
            got = list(simulate_batch(inputs, backend=backend).status)
        assert got == want, (backend, got, want)
