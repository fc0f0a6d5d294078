import numpy as np
import pytest

from ringnav.controllers import lyapunov_rate
from ringnav.dispatch import simulate
from ringnav.drivers.runner import run
from ringnav.metrics import compute_metrics
from ringnav.references.ring import Ring
from ringnav.scenarios import build_loop, load_scenario
from ringnav.sim import SimConfig


@pytest.fixture(scope="module")
def fig2():
    return run(load_scenario("fig2"))


def test_fig2_matches_the_paper_peaks_as_notes_item2_explains(fig2) -> None:
    # NOTES item 2: with theta_r from the tangent, the peaks are about 4.5 m/s and 5.8 rad/s.
    assert fig2.metrics["peak_abs_v"] == pytest.approx(4.5, abs=0.05)
    assert fig2.metrics["peak_abs_omega"] == pytest.approx(5.8, abs=0.1)
    assert fig2.metrics["circulation"] == "cw"


def test_fig2_errors_vanish_up_to_the_explicit_chattering_band(fig2) -> None:
    tr = fig2.trajectory
    gains = build_loop(fig2.scenario).controller.gains
    h = tr.dt
    # The explicit sign settles on a 2-cycle of amplitude ks h / (2 - k1 h).
    band = gains.ks * h / (2 - gains.k1 * h)
    assert np.max(np.abs(tr.e1[-2000:])) == pytest.approx(band, rel=0.02)
    assert abs(tr.e2[-1]) < 1e-3
    assert abs(tr.e3[-1]) < 1e-3
    assert fig2.metrics["final_radius_error"] < 1e-3


def test_fig2_errors_below_1e3_with_the_implicit_sign() -> None:
    res = run(load_scenario("fig2", ["controller.sign=implicit"]))
    m = res.metrics
    assert max(m["final_abs_e1"], m["final_abs_e2"], m["final_abs_e3"]) < 1e-3


def test_fig2_lyapunov_non_increasing_up_to_sampling(fig2) -> None:
    V = fig2.trajectory.V
    h = fig2.trajectory.dt
    gains = build_loop(fig2.scenario).controller.gains
    # V may rise only by the chattering of e1 within one sample: (ks h)^2 at most.
    assert np.max(np.diff(V)) <= (gains.ks * h) ** 2
    assert V[-1] < 1e-5 * V[0]


def _dv_mismatch(dt: float) -> float:
    sc = load_scenario("fig2", [f"sim.dt={dt}", f"sim.max_step={dt}", "sim.t_final=0.02"])
    loop = build_loop(sc)
    tr = simulate(loop, SimConfig(t_final=0.02, dt=dt, max_step=dt))
    e = np.stack((tr.e1, tr.e2, tr.e3), axis=-1)
    d = np.stack((tr.d1, tr.d2), axis=-1)
    rate = lyapunov_rate(e, d, loop.controller.gains)
    fd = np.diff(tr.V) / dt
    mid = 0.5 * (rate[1:] + rate[:-1])
    # before e1 first reaches zero the sign does not switch: compare there
    first_zero = int(np.argmax(np.sign(tr.e1) != np.sign(tr.e1[0])))
    return float(np.max(np.abs(fd[: first_zero - 1] - mid[: first_zero - 1])))


def test_dvdt_matches_32_with_error_shrinking_with_the_period() -> None:
    errs = [_dv_mismatch(dt) for dt in (4e-4, 2e-4, 1e-4)]
    assert errs[0] > errs[1] > errs[2]
    assert errs[2] < 0.3 * errs[0]


def test_fig3_errors_bounded_and_end_in_the_residual_set_of_34() -> None:
    from ringnav.controllers import residual_set_excess

    # A finer period than the default shrinks the O(h) explicit chattering band,
    # which (34), a continuous-time bound, does not account for.
    res = run(load_scenario("fig3", ["sim.dt=0.00025", "sim.t_final=12"]))
    tr = res.trajectory
    gains = build_loop(res.scenario).controller.gains
    D = float(np.max(np.hypot(tr.d1, tr.d2)))
    assert np.hypot(0.25, 0.15) + 1e-12 >= D
    assert gains.ks > D
    tail = slice(-4000, None)
    e = np.stack((tr.e1[tail], tr.e2[tail], tr.e3[tail]), axis=-1)
    assert np.all(residual_set_excess(e, gains, D) <= 0.0)
    assert np.max(np.abs(tr.e2[tail])) < 0.05
    assert res.metrics["peak_abs_e3"] < np.pi


def test_batch_members_equal_single_runs() -> None:
    sc = load_scenario("fig2", ["sim.t_final=1"])
    loop = build_loop(sc)
    q0 = np.array([[-3.1, 0.27, 0.7], [-2.5, 1.0, -1.0]])
    s0 = np.array([[-3.0, 0.25], [-2.6, 1.1]])
    from dataclasses import replace

    config = SimConfig(t_final=1.0)
    batch = simulate(replace(loop, q0=q0, s0=s0), config)
    for i in range(2):
        single = simulate(replace(loop, q0=q0[i], s0=s0[i]), config)
        for name, values in single.signals.items():
            np.testing.assert_allclose(batch.member(i).signals[name], values, rtol=0, atol=1e-12)


def test_divergence_is_a_status_not_a_crash() -> None:
    from dataclasses import replace

    loop = build_loop(load_scenario("fig2"))
    # The second member starts far beyond the divergence radius: it is marked and
    # masked, the first runs on untouched.
    q0 = np.array([[-3.1, 0.27, 0.78], [-3.1, 0.27, 0.78]])
    s0 = np.array([[-3.0, 0.25], [40.0, 0.25]])
    config = SimConfig(t_final=0.5, divergence_radius=30.0)
    tr = simulate(replace(loop, q0=q0, s0=s0), config)
    assert list(tr.status) == ["ok", "diverged"]
    assert np.all(np.isfinite(tr.member(0).x))
    assert np.all(np.isnan(tr.member(1).x))
    single = simulate(replace(loop, q0=q0[0], s0=s0[0]), config)
    np.testing.assert_allclose(tr.member(0).x, single.x, rtol=0, atol=1e-12)
    assert "1 run(s) diverged" in tr.message


def test_long_run_angles_stay_bounded_and_on_the_ring() -> None:
    # One simulated hour at a coarse period: headings are continuous outputs
    # built from wrapped states, so nothing accumulates or drifts.
    sc = load_scenario(
        "fig2",
        ["sim.t_final=3600", "sim.dt=0.1", "sim.max_step=0.1", "controller.sign=implicit"],
    )
    res = run(sc)
    tr = res.trajectory
    assert res.metrics["final_radius_error"] < 1e-3
    # clockwise at mu = 1 rad/s: the continuous heading has turned about -3600 rad
    assert tr.theta[-1] == pytest.approx(tr.theta[0] - 3600.0, rel=2e-3)
    after_transient = tr.t[1:] > 10.0
    assert np.all(np.abs(np.diff(tr.theta))[after_transient] < 0.11)
    m = compute_metrics(tr, ring=Ring(rho=2.0))
    assert m["circulation"] == "cw"
