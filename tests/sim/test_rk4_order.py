"""Convergence order of the RK4 step, as diffrax's ``test_ode_order`` checks its solvers.

Halving the step must divide the global error by about 2^4 = 16: on the
reference ODE (14)-(15) against a tight ``solve_ivp`` solution, and on the
sampled closed loop (inputs held between samples, so the inter-sample ODE is
smooth) against a run with a 256 times finer step. Every engine takes its RK4
tableau from :mod:`ringnav.sim.rk4`, so a wrong weight or stage time shows here
in each of them, without comparing engines with each other.
"""

from __future__ import annotations

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from ringnav.batch import simulate_batch
from ringnav.dispatch import simulate
from ringnav.references import Circle, Ring, VanDerPol
from ringnav.scenarios import build_loop, load_scenario
from ringnav.scenarios.pack import pack
from ringnav.sim import SimConfig
from ringnav.sim.rk4 import rk4_step

STEPS = (1, 2, 4, 8)


def _orders(errors: list[float]) -> np.ndarray:
    e = np.asarray(errors)
    return np.log2(e[:-1] / e[1:])


@pytest.mark.parametrize("direction", ["cw", "ccw"])
def test_rk4_is_fourth_order_on_the_reference_ode(direction: str) -> None:
    ref = VanDerPol(mu=1.0, eps=0.8, ring=Ring(rho=2.0, cx=0.3, cy=-0.2, direction=direction))
    z0 = np.array([-3.0, 0.25])
    t_final = 1.0
    exact = solve_ivp(ref.rhs, (0.0, t_final), z0, method="DOP853", rtol=1e-13, atol=1e-13).y[:, -1]
    errors = []
    for n in (20, 40, 80, 160):
        h = t_final / n
        z = z0.copy()
        for k in range(n):
            z = rk4_step(ref.rhs, k * h, z, h)
        errors.append(float(np.max(np.abs(z - exact))))
    assert errors[-1] < 1e-9
    np.testing.assert_allclose(_orders(errors), 4.0, atol=0.35)


def test_rk4_stage_times_are_used_for_a_time_dependent_field() -> None:
    # dz/dt = cos(t) z: a non-autonomous field catches wrong stage times.
    def f(t: float, z: np.ndarray) -> np.ndarray:
        return np.cos(t) * z

    exact = np.exp(np.sin(2.0))
    errors = []
    for n in (10, 20, 40, 80):
        h = 2.0 / n
        z = np.array([1.0])
        for k in range(n):
            z = rk4_step(f, k * h, z, h)
        errors.append(abs(float(z[0]) - exact))
    np.testing.assert_allclose(_orders(errors), 4.0, atol=0.35)


def _closed_loop_overrides(sign: str, reference: str) -> list[str]:
    return [
        f"controller.sign={sign}",
        f"reference.kind={reference}",
        "sim.t_final=1",
        "sim.dt=0.05",
    ]


@pytest.mark.parametrize(
    ("sign", "reference"),
    [("explicit", "vdp"), ("implicit", "vdp"), ("saturation", "circle")],
)
def test_sampled_engine_is_fourth_order_in_max_step(sign: str, reference: str) -> None:
    # fig3: with the sinusoidal disturbance, evaluated at every stage time.
    sc = load_scenario("fig3", _closed_loop_overrides(sign, reference))
    loop = build_loop(sc)

    def final(m: int) -> np.ndarray:
        tr = simulate(loop, SimConfig(t_final=1.0, dt=0.05, max_step=0.05 / m))
        return np.array([tr.x[-1], tr.y[-1], tr.theta[-1], tr.x_r[-1], tr.y_r[-1]])

    fine = final(256)
    errors = [float(np.max(np.abs(final(m) - fine))) for m in STEPS]
    np.testing.assert_allclose(_orders(errors), 4.0, atol=0.35)


@pytest.mark.parametrize("backend", ["numpy", "python"])
def test_batch_kernels_are_fourth_order_in_max_step(backend: str) -> None:
    overrides = _closed_loop_overrides("implicit", "vdp")

    def final(m: int) -> np.ndarray:
        inputs = pack(load_scenario("fig3", [*overrides, f"sim.max_step={0.05 / m}"]), {})
        return simulate_batch(inputs, backend=backend).final[0, :]  # type: ignore[arg-type]

    fine = final(256)
    errors = [float(np.max(np.abs(final(m) - fine))) for m in STEPS]
    np.testing.assert_allclose(_orders(errors), 4.0, atol=0.35)


def test_circle_reference_is_exact_under_rk4() -> None:
    # A constant phase rate: RK4 is exact, whatever the step.
    ref = Circle(rate=1.5, ring=Ring(rho=2.0, direction="ccw"))
    z = ref.initial_state(0.3)
    for k in range(10):
        z = rk4_step(ref.rhs, 0.1 * k, z, 0.1)
    assert float(z[0]) == pytest.approx(0.3 + 1.5, abs=1e-14)
