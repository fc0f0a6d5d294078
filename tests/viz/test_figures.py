"""The figures a reader sees: labelled axes, legends off the data, chattering drawn as
mean and envelope, disturbances shown, SI units, titles that say what the figure is.

Checked on the matplotlib Figure objects (:func:`ringnav.viz.layout.unreadable`), not on
pixels.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
import pytest
from matplotlib.collections import PolyCollection
from matplotlib.figure import Figure

from ringnav.drivers.runner import RunResult, run
from ringnav.io.outdir import save_figure
from ringnav.io.results import PhaseScan
from ringnav.references.ring import Ring
from ringnav.scenarios.loader import load_scenario
from ringnav.viz import batch_figures, compare, estimation, figures
from ringnav.viz.figures import figure_title, panel_figure, panels_of, run_figure
from ringnav.viz.layout import unreadable as problems


@pytest.fixture(scope="module")
def explicit() -> RunResult:
    return run(load_scenario("fig2", ["sim.t_final=3.0"]))


@pytest.fixture(scope="module")
def implicit() -> RunResult:
    return run(load_scenario("fig2", ["sim.t_final=3.0", "controller.sign=implicit"]))


@pytest.fixture(scope="module")
def disturbed() -> RunResult:
    return run(load_scenario("fig3", ["sim.t_final=3.0"]))


def _by_ylabel(fig: Figure, text: str) -> Any:
    return next(ax for ax in fig.axes if ax.get_ylabel() == text)


def test_every_run_figure_and_panel_is_labelled_and_uncovered(
    explicit: RunResult, disturbed: RunResult
) -> None:
    for res in (explicit, disturbed):
        fig = run_figure(res.trajectory, res.ring, title=figure_title(res))
        assert problems(fig) == []
        for name in panels_of(res.trajectory):
            assert problems(panel_figure(name, res.trajectory, res.ring)) == [], name


def test_each_axis_holds_one_unit(explicit: RunResult) -> None:
    fig = run_figure(explicit.trajectory, explicit.ring)
    units = {ax.get_ylabel().rsplit("[", 1)[1] for ax in fig.axes}
    assert {"m]", "rad]", "m/s]", "rad/s]", "m$^2$]"} <= units
    # e1, e2 (m) and e3 (rad) on separate axes; v (m/s) and omega (rad/s) too
    assert _by_ylabel(fig, "$e_1$, $e_2$ [m]") is not _by_ylabel(fig, "$e_3$ [rad]")
    v_ax = _by_ylabel(fig, "$v$ [m/s]")
    assert all("omega" not in line.get_label() for line in v_ax.lines)


def test_chattering_v_is_drawn_as_mean_and_envelope(explicit: RunResult) -> None:
    v_ax = _by_ylabel(run_figure(explicit.trajectory, explicit.ring), "$v$ [m/s]")
    (band,) = [c for c in v_ax.collections if isinstance(c, PolyCollection)]
    assert "min-max over" in band.get_label()
    (mean,) = [ln for ln in v_ax.lines if "mean over" in ln.get_label()]
    assert mean.get_label().endswith(" s")  # the window is named, in seconds
    # on the ring the explicit sign swings v between -0.5 and 4.5 m/s; the mean is ~ v_r = 2
    t, y = np.asarray(mean.get_xdata()), np.asarray(mean.get_ydata())
    late = (t > 2.5) & (t < 2.9)
    assert np.all(np.abs(y[late] - 2.0) < 0.1)
    xy = band.get_paths()[0].vertices
    on_ring = xy[(xy[:, 0] > 2.5) & (xy[:, 0] < 2.9), 1]
    assert on_ring.min() == pytest.approx(-0.5, abs=0.05)
    assert on_ring.max() == pytest.approx(4.5, abs=0.05)


def test_a_smooth_input_keeps_the_plain_line(implicit: RunResult) -> None:
    v_ax = _by_ylabel(run_figure(implicit.trajectory, implicit.ring), "$v$ [m/s]")
    assert not [c for c in v_ax.collections if isinstance(c, PolyCollection)]
    assert [ln.get_label() for ln in v_ax.lines] == ["$v$"]


def test_disturbed_run_plots_d1_d2_and_says_so(disturbed: RunResult, explicit: RunResult) -> None:
    fig = run_figure(disturbed.trajectory, disturbed.ring, title=figure_title(disturbed))
    d1 = _by_ylabel(fig, "$d_1$ [m/s]")
    d2 = _by_ylabel(fig, "$d_2$ [rad/s]")
    t = disturbed.trajectory.t
    assert np.max(np.asarray(d1.lines[0].get_ydata())) == pytest.approx(
        np.max(0.25 * np.sin(0.5 * t)), rel=1e-6
    )
    assert np.asarray(d2.lines[0].get_ydata())[0] == pytest.approx(0.15)
    title = fig.get_suptitle()
    assert title.startswith("Fig. 3: VdP reference, d1 = 0.25 sin(0.5 t)")
    assert "disturbed" in title
    assert "disturbances" not in panels_of(explicit.trajectory)
    assert "disturbed" not in figure_title(explicit)


def test_suptitle_comes_from_the_scenario_description(explicit: RunResult) -> None:
    assert figure_title(explicit) == (
        "Fig. 2: VdP reference, no disturbance, paper gains and start (scenario fig2)"
    )


def capture(monkeypatch: pytest.MonkeyPatch, *modules: Any) -> list[Figure]:
    """Figures the modules save, kept (and still written)."""
    saved: list[Figure] = []

    def keep(fig: Figure, path: Path, **kw: Any) -> None:
        saved.append(fig)
        save_figure(fig, path, **kw)

    for module in modules:
        monkeypatch.setattr(module, "save_figure", keep)
    return saved


def test_comparison_figure_is_labelled_with_one_legend_outside(
    explicit: RunResult, implicit: RunResult, monkeypatch: pytest.MonkeyPatch, tmp_path: Path
) -> None:
    saved = capture(monkeypatch, compare)
    compare.save_comparison(
        [explicit, implicit], ["explicit", "implicit"], tmp_path / "c.png", title="Fig. 8: test"
    )
    (fig,) = saved
    assert problems(fig) == []
    assert fig.get_suptitle() == "Fig. 8: test"
    assert len(fig.legends) == 1
    assert all(ax.get_legend() is None for ax in fig.axes)
    texts = [t.get_text() for t in fig.legends[0].get_texts()]
    assert texts[:3] == ["ring", "explicit", "implicit"]


def test_portrait_is_labelled(monkeypatch: pytest.MonkeyPatch, tmp_path: Path) -> None:
    saved = capture(monkeypatch, figures)
    figures.save_run_figures(run(load_scenario("fig1", ["sim.t_final=2.0"])), tmp_path)
    (fig,) = saved
    assert problems(fig) == []


def test_estimation_figure_is_in_si_units(monkeypatch: pytest.MonkeyPatch, tmp_path: Path) -> None:
    pytest.importorskip("mujoco")
    res = run(load_scenario("exp7", ["sim.t_final=2"]))
    saved = capture(monkeypatch, estimation)
    estimation.save_estimation_figure(res, tmp_path / "estimation.png")
    (fig,) = saved
    assert problems(fig) == []
    labels = [ax.get_ylabel() for ax in fig.axes]
    assert labels[1].endswith("[m]")
    assert labels[2].endswith("[rad]")
    # metres, not centimetres: the plotted error is the recorded one
    line = fig.axes[1].lines[0]
    assert np.array_equal(line.get_ydata(), res.trajectory.signals["est_pos_error"])
    assert fig.get_suptitle().startswith("Fig. 7 (scenario exp7)")
    # the replica's d1, d2 are true minus commanded velocities, not an applied disturbance
    title = figure_title(res)
    assert "true minus commanded" in title
    assert "disturbed run" not in title
    assert problems(run_figure(res.trajectory, res.ring, title=title)) == []


RING = Ring(cx=0.0, cy=0.0, rho=2.0, direction="cw")


def test_study_figures_are_labelled(monkeypatch: pytest.MonkeyPatch, tmp_path: Path) -> None:
    saved = capture(monkeypatch, batch_figures)
    rng = np.random.default_rng(0)
    g = np.linspace(-6, 6, 7)
    x, y = np.meshgrid(g, g)
    names = ("peak_pos_error", "peak_abs_omega", "peak_abs_v", "time_to_ring")
    refs, headings = ("vdp", "circle"), ("toward-centre", "along-ring")
    masked = np.hypot(x, y) < 1
    metrics = {
        r: {h: {n: rng.uniform(0.1, 5, x.shape) for n in names} for h in headings} for r in refs
    }
    fails = {r: {h: np.abs(x) > 5 for h in headings} for r in refs}
    data = {"x": x, "y": y, "ring": RING, "metrics": metrics, "fails": fails, "masked": masked}
    batch_figures.entry_map_figures({**data, "t_final": 8.0}, tmp_path)
    D = np.linspace(0, 3.75, 5)
    measured = {
        "sinusoid": {"ultimate_abs_e1": D / 3 + 1e-3, "ultimate_abs_sin_e3": D / 10 + 1e-4},
        "random": {
            "ultimate_abs_e1": np.tile(D[:, None] / 4, 2),
            "ultimate_abs_sin_e3": np.tile(D[:, None] / 12, 2),
        },
    }
    failed = {"sinusoid": np.zeros(5, bool), "random": np.zeros((5, 2), bool)}
    bound = {"bound_e1": D / 2, "bound_sin_e3": D / 8}
    batch_figures.disturbance_bound_figure(
        {"D": D, "ks": 2.5, "dt": 1e-3, "measured": measured, "failed": failed, **bound}, tmp_path
    )
    factor = np.array([0.25, 0.5, 1.0, 2.0, 4.0])
    gains = ("k1", "k2", "k3", "ks")
    metric_names = ("peak_abs_v", "peak_abs_omega", "final_radius_error")
    batch_figures.gains_figure(
        {
            "metric_names": metric_names,
            "factor": factor,
            "metrics": {k: {n: rng.uniform(1, 2, 5) for n in metric_names} for k in gains},
            "base": "fig3",
        },
        tmp_path,
    )
    assert len(saved) == 5
    for fig in saved:
        assert problems(fig) == [], fig.get_suptitle()


def test_phase_scan_figure_is_labelled(monkeypatch: pytest.MonkeyPatch, tmp_path: Path) -> None:
    saved = capture(monkeypatch, compare)
    phase = np.linspace(-np.pi, np.pi, 73)
    scan = PhaseScan(
        phase=phase,
        peak_abs_v={"cw": 5 + np.cos(phase), "ccw": 5 + np.sin(phase)},
        peak_abs_omega={"cw": 12 + 10 * np.cos(phase), "ccw": 12 + 10 * np.sin(phase)},
        nearest_phase=3.05,
    )
    compare.save_phase_scan(scan, tmp_path / "scan.png")
    (fig,) = saved
    assert problems(fig) == []
