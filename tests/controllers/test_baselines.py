"""The benchmark's baseline controllers: GVF, pure pursuit and Kanayama's law."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from ringnav.controllers.base import InputLimits
from ringnav.controllers.gvf import GuidingVectorFieldController
from ringnav.controllers.kanayama import KanayamaController
from ringnav.controllers.pure_pursuit import PurePursuitController
from ringnav.core.angles import wrap
from ringnav.core.errors import ConfigError
from ringnav.dispatch import simulate
from ringnav.references.base import ReferenceSignals
from ringnav.references.circle import Circle
from ringnav.references.governor import GovernedVanDerPol
from ringnav.references.ring import Ring
from ringnav.references.vdp import VanDerPol
from ringnav.sim import ClosedLoop, SimConfig

RHO = 2.0
RING = Ring(rho=RHO)
LIMITS = InputLimits(max_v=3.0, max_omega=6.0, max_wheel_speed=50.0)
CFG = SimConfig(t_final=15.0, dt=4e-3, max_step=4e-3)
GVF = GuidingVectorFieldController(ring=RING, speed=2.0, k_e=1.0, k_n=4.0)
PP = PurePursuitController(
    ring=RING, speed=2.0, lookahead=1.0, rotate_min_angle=np.pi / 4, rotate_speed=1.8
)
DUMMY_REF = ReferenceSignals(*(np.zeros(()) for _ in range(5)))


def _path_run(ctrl: GuidingVectorFieldController | PurePursuitController, q0: np.ndarray):  # type: ignore[no-untyped-def]
    circle = Circle(rate=1.0, ring=RING)
    s0 = np.arctan2(q0[..., 1], q0[..., 0])[..., None]
    return simulate(ClosedLoop(reference=circle, controller=ctrl, q0=q0, s0=s0, limits=LIMITS), CFG)


def _starts() -> np.ndarray:
    # 4 rho at three polar angles, heading toward the centre, along cw, and away.
    out = []
    for polar in (0.3, 2.0, 4.0):
        p = 4 * RHO * np.array([np.cos(polar), np.sin(polar)])
        for heading in (polar + np.pi, polar - np.pi / 2, polar):
            out.append([*p, wrap(heading)])
    return np.array(out)


@pytest.mark.parametrize("ctrl", [GVF, PP], ids=["gvf", "pure-pursuit"])
def test_path_followers_reach_the_ring_clockwise(
    ctrl: GuidingVectorFieldController | PurePursuitController,
) -> None:
    tr = _path_run(ctrl, _starts())
    assert tr.ok
    r = np.hypot(tr.x, tr.y)
    assert np.all(np.abs(r[:, -1] - RHO) < 0.01 * RHO)
    # Clockwise: the polar angle decreases over the last seconds.
    phi = np.unwrap(np.arctan2(tr.y[:, -500:], tr.x[:, -500:]), axis=-1)
    assert np.all(phi[:, -1] < phi[:, 0])


def test_gvf_field_is_the_cw_tangent_on_the_ring_and_points_in_off_it() -> None:
    phi = np.linspace(0, 2 * np.pi, 17)
    on = RHO * np.stack([np.cos(phi), np.sin(phi)], axis=-1)
    chi = GVF.field(on)
    tangent_cw = np.stack([np.sin(phi), -np.cos(phi)], axis=-1)
    np.testing.assert_allclose(chi / np.linalg.norm(chi, axis=-1)[:, None], tangent_cw, atol=1e-12)
    outside = 3 * on
    radial = np.sum(GVF.field(outside) * outside, axis=-1)
    assert np.all(radial < 0)
    assert np.all(np.sum(GVF.field(0.3 * on) * on, axis=-1) > 0)


@given(
    st.floats(min_value=-8, max_value=8),
    st.floats(min_value=-8, max_value=8),
    st.floats(min_value=-np.pi, max_value=np.pi),
)
@settings(max_examples=60, deadline=None)
def test_gvf_omega_d_is_the_rate_of_the_desired_direction(x: float, y: float, th: float) -> None:
    # omega_d equals d(theta_d)/dt along the nominal motion dp/dt = s m, and the
    # controller returns omega_d + k_n sin(theta_d - theta).
    if np.hypot(x, y) < 0.2:
        return
    q = np.array([x, y, th])
    h = 1e-6
    m = np.array([np.cos(th), np.sin(th)])
    chi0 = GVF.field(q[:2])
    chi1 = GVF.field(q[:2] + GVF.speed * m * h)
    theta_d0 = np.arctan2(chi0[1], chi0[0])
    rate = float(wrap(np.arctan2(chi1[1], chi1[0]) - theta_d0)) / h
    u = GVF(q, np.zeros(3), DUMMY_REF, 0.01)
    expected = rate + GVF.k_n * np.sin(theta_d0 - th)
    assert u[0] == GVF.speed
    assert abs(u[1] - expected) < 1e-4 * max(1.0, abs(expected))


def test_pure_pursuit_carrot_and_curvature() -> None:
    # On the ring, heading along it: the carrot is a chord of length L ahead and
    # the curvature 2 y_L / L^2 is exactly 1/rho (no steady-state error).
    for polar in np.linspace(-3, 3, 7):
        p = RHO * np.array([np.cos(polar), np.sin(polar)])
        c = PP.carrot(p)
        assert abs(np.linalg.norm(c - p) - PP.lookahead) < 1e-12
        assert np.arctan2(c[1], c[0]) == pytest.approx(float(wrap(polar - 2 * np.arcsin(0.25))))
        q = np.array([*p, polar - np.pi / 2])
        u = PP(q, np.zeros(3), DUMMY_REF, 0.01)
        assert u[0] == pytest.approx(2.0)
        assert u[1] == pytest.approx(-2.0 / RHO)
    # Farther than L from the ring: the carrot is the nearest ring point.
    far = np.array([5.0, 1.0])
    np.testing.assert_allclose(PP.carrot(far), RHO * far / np.linalg.norm(far))
    # Facing away from the carrot: rotate in place.
    u = PP(np.array([5.0, 0.0, 0.0]), np.zeros(3), DUMMY_REF, 0.01)
    assert u[0] == 0.0
    assert abs(u[1]) == PP.rotate_speed


def test_path_followers_have_no_lyapunov_function() -> None:
    e = np.zeros((4, 3))
    assert np.all(np.isnan(GVF.lyapunov(e)))
    assert np.all(np.isnan(PP.lyapunov(e)))


@pytest.mark.parametrize(
    ("cls", "kwargs", "field"),
    [
        (GuidingVectorFieldController, {"ring": RING, "speed": 2.0, "k_e": 0.0, "k_n": 1.0}, "k_e"),
        (
            GuidingVectorFieldController,
            {"ring": RING, "speed": -1.0, "k_e": 1.0, "k_n": 1.0},
            "speed",
        ),
        (
            PurePursuitController,
            {
                "ring": RING,
                "speed": 2.0,
                "lookahead": 1.0,
                "rotate_min_angle": 4.0,
                "rotate_speed": 1.0,
            },
            "rotate_min_angle",
        ),
        (KanayamaController, {"kx": 1.0, "ky": 0.0, "ktheta": 1.0}, "ky"),
        (GuidingVectorFieldController, {"ring": 2.0, "speed": 2.0, "k_e": 1.0, "k_n": 1.0}, "ring"),
    ],
)
def test_validation_names_the_field(cls: type, kwargs: dict[str, object], field: str) -> None:
    with pytest.raises(ConfigError, match=field):
        cls(**kwargs)


@pytest.mark.parametrize("governed", [False, True])
def test_kanayama_on_vdp_reaches_the_ring(governed: bool) -> None:
    vdp = VanDerPol(mu=1.0, eps=0.8, ring=RING)
    ref = GovernedVanDerPol(oscillator=vdp, v_max=2.4, omega_max=3.0) if governed else vdp
    ctrl = KanayamaController(kx=0.8, ky=2.0, ktheta=6.25)
    q0 = np.array([[-3.1, 0.27, np.pi / 4], [3.0, -3.0, 0.0], [0.5, 2.6, -2.0]])
    s0 = q0[:, :2] + np.array([0.1, -0.02])
    tr = simulate(ClosedLoop(reference=ref, controller=ctrl, q0=q0, s0=s0, limits=LIMITS), CFG)
    assert tr.ok
    r = np.hypot(tr.x, tr.y)
    assert np.all(np.abs(r[:, -1] - RHO) < 0.01 * RHO)
    assert np.all(np.abs(tr.e1[:, -1]) + np.abs(tr.e2[:, -1]) < 1e-3)


def test_kanayama_lyapunov_decreases_without_limits() -> None:
    # Along the continuous loop dV/dt = -Kx e1^2 - v_r Ktheta/Ky sin^2 e3 <= 0;
    # sampled at 1 ms, V is nonincreasing up to the sampling error.
    vdp = VanDerPol(mu=1.0, eps=0.8, ring=RING)
    ctrl = KanayamaController(kx=0.8, ky=2.0, ktheta=6.25)
    q0 = np.array([-3.1, 0.27, np.pi / 4])
    s0 = np.array([-3.0, 0.25])
    tr = simulate(
        ClosedLoop(reference=vdp, controller=ctrl, q0=q0, s0=s0), SimConfig(t_final=5.0, dt=1e-3)
    )
    dv = np.diff(tr.V)
    assert np.max(dv) < 1e-6
    assert tr.V[-1] < 0.05 * tr.V[0]
