import numpy as np
import pytest

from ringnav.metrics import circulation, compute_metrics, peak, peak_abs, peak_event, time_to_ring
from ringnav.references.ring import Ring
from ringnav.sim import SIGNALS, Trajectory


def _circle_traj(direction: float, n: int = 1001) -> Trajectory:
    t = np.linspace(0, 10, n)
    r = 2.0 + np.exp(-t)
    phi = direction * t
    sig = {k: np.zeros(n) for k in SIGNALS}
    sig.update(t=t, x=r * np.cos(phi), y=r * np.sin(phi), e1=np.exp(-t), v=np.full(n, 2.0))
    return Trajectory(signals=sig)


def test_time_to_ring_is_last_exit_from_tolerance() -> None:
    t = np.arange(6.0)
    err = np.array([1.0, 0.0, 1.0, 0.0, 0.0, 0.0])
    assert time_to_ring(t, err, 0.5) == 3.0
    assert np.isnan(time_to_ring(t, np.ones(6), 0.5))
    assert time_to_ring(t, np.zeros(6), 0.5) == 0.0


@pytest.mark.parametrize(("sign", "name"), [(1.0, "ccw"), (-1.0, "cw")])
def test_metrics_on_a_synthetic_spiral(sign: float, name: str) -> None:
    tr = _circle_traj(sign)
    assert circulation(tr, Ring(rho=2.0)) == name
    m = compute_metrics(tr, ring=Ring(rho=2.0))
    # radius error exp(-t) < 0.02 from t = ln(50) = 3.91 s on
    assert m["time_to_ring"] == pytest.approx(np.log(50), abs=0.011)
    assert m["peak_abs_e1"] == pytest.approx(1.0)
    assert m["iae_pos_5s"] == pytest.approx(1 - np.exp(-5), abs=0.01)
    assert m["final_radius_error"] == pytest.approx(np.exp(-10))
    assert m["peak_abs_v"] == 2.0


def test_the_three_peaks_differ_only_where_their_meanings_do() -> None:
    """One function per meaning of "peak", shared by the single-run, estimation and
    fleet metrics: NaN-skipping max, peak magnitude, and an event's peak (0 if none)."""
    a = np.array([np.nan, -3.0, 2.0, np.nan])
    assert (peak(a), peak_abs(a), peak_event(a)) == (2.0, 3.0, 2.0)
    nan = np.full(3, np.nan)
    assert np.isnan(peak(nan))
    assert np.isnan(peak_abs(nan))
    assert peak_event(nan) == 0.0
    assert np.isnan(peak_abs(np.array([])))
    assert peak_event(np.array([])) == 0.0
    inf = np.array([np.inf, 1.0])  # a diverged sample: the run's peak, not an event's
    assert (peak(inf), peak_abs(-inf), peak_event(inf)) == (np.inf, np.inf, 1.0)
