"""The stepper (``batch/stepper.py``) driven one step at a time from outside a kernel, and
the streamed metrics' state on floats and on arrays."""

from __future__ import annotations

import math

import numpy as np
import pytest

from ringnav.batch import layout as L
from ringnav.batch import stepper
from ringnav.batch.closed_loop import Table
from ringnav.batch.scalar import run_members_python
from ringnav.core.elementary import SCALAR, rebind
from ringnav.metrics import stream
from ringnav.scenarios.loader import load_scenario

try:
    from ringnav.scenarios.pack import pack
except ImportError:  # before the packing moved above the engines
    from ringnav.batch import pack  # type: ignore[attr-defined,no-redef]

# The interpreted copies an environment would use (the kernels' scalar functions).
prepare = rebind(stepper.prepare, SCALAR)
init = rebind(stepper.init, SCALAR)
step = rebind(stepper.step, SCALAR)
finish = rebind(stepper.finish, SCALAR)


def _batch(sets: list[str], n: int = 3, base: str = "fig3") -> object:
    rng = np.random.default_rng(7)
    x = rng.uniform(-2, 2, n)
    cols = {"robot.x0": x, "robot.y0": rng.uniform(-2, 2, n), "reference.x0": x + 0.2}
    return pack(load_scenario(base, ["sim.t_final=0.5", *sets]), cols)


def _kernel(i: object) -> tuple[np.ndarray, np.ndarray]:
    c = i.config  # type: ignore[attr-defined]
    n = i.params.shape[0]  # type: ignore[attr-defined]
    M, F = np.full((n, L.N_METRICS), np.nan), np.zeros((n, L.N_FINAL))
    run_members_python(
        i.params, i.q0, i.s0, i.table, i.table_start, i.table_len, i.valid,  # type: ignore[attr-defined]
        c.n_steps, c.dt, c.substeps, c.divergence_radius, M, F,
    )  # fmt: skip
    return M, F


def _episode(i: object, m: int, actions: object = None) -> tuple[object, list[object], int]:
    """Member ``m`` stepped by hand: the last state, the samples, the steps taken."""
    c = i.config  # type: ignore[attr-defined]
    run = stepper.Run(c.n_steps, c.dt, c.substeps, c.divergence_radius)
    tab = Table(i.table, i.table_start[m], i.table_len[m])  # type: ignore[attr-defined]
    mb = prepare(i.params[m], tab, run)  # type: ignore[attr-defined]
    st = init(mb, i.q0[m], i.s0[m])  # type: ignore[attr-defined]
    samples = []
    k = 0
    with np.errstate(all="ignore"):
        for k in range(run.n + 1):
            act = stepper.NO_ACTION if actions is None else actions(k)  # type: ignore[operator]
            st, smp = step(mb, st, k, act)
            samples.append(smp)
            if not st.alive:
                break
    return (mb, st), samples, k


@pytest.mark.parametrize(
    "sets",
    [
        [],
        ["controller.sign=implicit", "disturbance.kind=random", "disturbance.hold=0.1"],
        ["reference.kind=circle", "controller.sign=saturation", "controller.phi=0.05"],
    ],
)
def test_stepping_by_hand_is_the_member_kernel_bit_for_bit(sets: list[str]) -> None:
    i = _batch(sets)
    M, F = _kernel(i)
    for m in range(M.shape[0]):
        (mb, st), _, k = _episode(i, m)
        assert k == i.config.n_steps  # type: ignore[attr-defined]
        np.testing.assert_array_equal(np.asarray(finish(mb, st), dtype=float), M[m])
        np.testing.assert_array_equal(np.asarray(stepper.final_pose(mb, st)), F[m])


def test_a_zero_residual_is_no_action_and_an_override_is_applied() -> None:
    i = _batch([], base="fig2")
    (mb, plain), law, _ = _episode(i, 0)
    zero = stepper.Action(stepper.ACT_RESIDUAL, 0.0, 0.0)
    (_, residual), _, _ = _episode(i, 0, lambda k: zero)
    np.testing.assert_array_equal(np.array(finish(mb, residual)), np.array(finish(mb, plain)))
    # a residual is added to the law's output, an override replaces it
    bump = stepper.Action(stepper.ACT_RESIDUAL, 0.25, -0.5)
    _, bumped, _ = _episode(i, 0, lambda k: bump)
    assert bumped[0].v == law[0].v + 0.25
    assert bumped[0].omega == law[0].omega - 0.5
    stop = stepper.Action(stepper.ACT_OVERRIDE, 0.0, 0.0)
    (_, still), samples, _ = _episode(i, 0, lambda k: stop)
    assert (samples[-1].v, samples[-1].omega) == (0.0, 0.0)
    # the robot stands still (fig2 has no disturbance); only its heading is wrapped
    q0 = i.q0[0]  # type: ignore[attr-defined]
    assert (still.x, still.y) == (q0[0], q0[1])
    assert math.isclose(math.remainder(still.th - q0[2], 2 * math.pi), 0.0, abs_tol=1e-12)


def test_a_non_finite_action_stops_the_run_at_that_sample() -> None:
    i = _batch([])
    dt = i.config.dt  # type: ignore[attr-defined]
    bad = stepper.Action(stepper.ACT_OVERRIDE, math.nan, 0.0)
    (mb, st), _, k = _episode(i, 0, lambda k: bad if k == 40 else stepper.NO_ACTION)
    assert k == 40
    assert not st.alive
    row = dict(zip(stream.STREAMED_METRICS, finish(mb, st), strict=True))
    assert row["diverged_at"] == 40 * dt
    assert math.isfinite(row["peak_abs_v"])  # the samples before it count


def _float_state(rng: np.random.Generator) -> stream.MetricsState:
    """A state some samples into a run (finite peaks and sums)."""
    s = stream.metrics_init(0.0)
    clock = stream.metrics_clock(20, 0.5)
    ring = stream.metrics_ring(0.0, 0.0, 1.0)
    for k in range(int(rng.integers(0, 20))):
        sample = tuple(rng.normal(size=7))
        s = stream.metrics_update(s, True, bool(rng.random() < 0.97), k, sample, ring, clock)
    return s


def test_metrics_update_on_arrays_is_the_update_of_each_member() -> None:
    """``f(X)[i] == f(X[i])``: one update serves the member kernels (floats) and the
    numpy kernel (one value per member), alive or stopped, inside or outside each window."""
    rng = np.random.default_rng(3)
    N = 64
    states = [_float_state(rng) for _ in range(N)]
    S = stream.MetricsState(*(np.array(f) for f in zip(*states, strict=True)))
    alive = np.array([s.died != s.died for s in states]) & (rng.random(N) < 0.9)
    ok = rng.random(N) < 0.9
    sample = rng.normal(size=(7, N))
    sample[0, :4] = np.nan  # a non-finite pose: off the ring, whatever else
    ring = stream.metrics_ring(rng.normal(size=N), rng.normal(size=N), rng.uniform(0.5, 2, N))
    clock = stream.metrics_clock(20, 0.5)
    for k in (0, 10, 17, 18, 20):  # before and in the second half, the tail, the last
        out = stream.metrics_update(S, alive, ok, k, tuple(sample), ring, clock)
        for m in range(N):
            ring_m = stream.MetricsRing(*(float(f[m]) for f in ring))
            one = stream.metrics_update(
                states[m], bool(alive[m]), bool(ok[m]), k, tuple(sample[:, m]), ring_m, clock
            )
            np.testing.assert_array_equal(np.array([f[m] for f in out]), np.array(one, float))
        fin = stream.finish_metrics(out, clock)
        for m in (0, N // 2, N - 1):
            one = stream.metrics_update(
                states[m], bool(alive[m]), bool(ok[m]), k, tuple(sample[:, m]),
                stream.MetricsRing(*(float(f[m]) for f in ring)), clock,
            )  # fmt: skip
            expect = np.array(stream.finish_metrics(one, clock), float)
            np.testing.assert_array_equal(np.array([np.asarray(f)[m] for f in fin]), expect)
