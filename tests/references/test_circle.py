import numpy as np
import pytest

from ringnav.core.errors import ConfigError
from ringnav.references import Circle, Ring
from ringnav.scenarios import load_scenario
from ringnav.scenarios.build import build_reference


@pytest.mark.parametrize(("direction", "sign"), [("cw", -1.0), ("ccw", 1.0)])
def test_circle_signals_are_consistent(direction: str, sign: float) -> None:
    c = Circle(rate=0.5, ring=Ring(cx=1.0, cy=-1.0, rho=2.0, direction=direction))
    s = c.initial_state(0.3)
    sig = c.signals(0.0, s)
    assert float(np.hypot(sig.x_r - 1.0, sig.y_r + 1.0)) == pytest.approx(2.0)
    assert float(sig.v_r) == pytest.approx(1.0)
    assert float(sig.omega_r) == pytest.approx(sign * 0.5)
    # heading is the direction of motion
    ds = c.rhs(0.0, s) * 1e-6
    nxt = c.signals(0.0, s + ds)
    motion = np.arctan2(nxt.y_r - sig.y_r, nxt.x_r - sig.x_r)
    assert float(np.angle(np.exp(1j * (motion - sig.theta_r)))) == pytest.approx(0.0, abs=1e-5)


def test_nearest_phase_points_at_robot() -> None:
    c = Circle(rate=1.0, ring=Ring(rho=2.0))
    phi = c.nearest_phase(-3.1, 0.27)
    assert phi == pytest.approx(np.arctan2(0.27, -3.1))


def test_phase_is_wrapped() -> None:
    c = Circle(rate=1.0, ring=Ring(rho=1.0))
    assert float(c.normalize(np.array([7.0]))[0]) == pytest.approx(7.0 - 2 * np.pi)


def test_rate_validated_under_its_own_name_and_the_scenario_key() -> None:
    with pytest.raises(ConfigError, match=r"^rate: must be > 0"):
        Circle(rate=0.0, ring=Ring(rho=1.0))
    with pytest.raises(ConfigError, match=r"^reference\.mu: must be > 0, got 0\.0$"):
        build_reference(load_scenario("fig2", ["reference.kind=circle", "reference.mu=0"]))
