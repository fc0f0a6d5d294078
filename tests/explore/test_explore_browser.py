"""End-to-end: ``ringnav explore`` in headless Chromium (the tests share one tab, in order)."""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Any

import pytest

from ringnav.cli import main
from ringnav.drivers.runner import run
from ringnav.explore.probe import POINT_JS
from ringnav.scenarios.loader import load_scenario

pytestmark = pytest.mark.browser


def data(page: Any, name: str, column: str) -> list[Any]:
    """A column of the page's ColumnDataSource ``name``, as the browser holds it."""
    return list(
        page.evaluate(
            "([n, c]) => Array.from(Bokeh.documents[0].get_model_by_name(n).data[c])",
            [name, column],
        )
    )


def page_metrics(page: Any) -> dict[str, Any]:
    return dict(zip(data(page, "metrics", "metric"), data(page, "metrics", "value"), strict=True))


def redraws(page: Any) -> int:
    return int(page.evaluate("window.ringnav_drawn ? window.ringnav_drawn.count : 0"))


def wait_redraw(page: Any, after: int) -> None:
    page.wait_for_function(
        f"window.ringnav_drawn && window.ringnav_drawn.count > {after}", timeout=30_000
    )


def drag(page: Any, source: str, dx: float, dy: float) -> None:
    """Drag the first point of ``source`` by (dx, dy) pixels, as a user would."""
    x, y = page.evaluate(POINT_JS, source)
    page.mouse.move(x, y)
    page.mouse.down()
    page.mouse.move(x + dx, y + dy, steps=8)
    page.mouse.up()


def close(a: Any, b: Any) -> bool:
    if isinstance(a, float) and isinstance(b, float):
        return abs(a - b) <= 1e-12 * max(1.0, abs(a))
    return bool(a == b)


def test_the_page_shows_the_run_of_ringnav_run(page: Any) -> None:
    expected = run(load_scenario("fig2")).metrics
    shown = page_metrics(page)
    for key in ("peak_abs_v", "peak_abs_omega", "peak_pos_error", "time_to_ring"):
        assert close(shown[key], expected[key]), key
    assert data(page, "trajectory", "x")[0] == -3.1
    t = data(page, "trajectory", "t")
    assert t[0] == 0.0
    assert t[-1] == 20.0  # the whole run, drawn from at most PATH_POINTS samples
    assert max(data(page, "series", "omega")) == max(run(load_scenario("fig2")).trajectory.omega)
    assert page.locator(".rn-reference-mu input").input_value() == "1.0"
    assert not page.errors


def test_dragging_the_start_changes_the_trajectory_and_metrics(page: Any) -> None:
    before_metrics = page_metrics(page)
    before_x = data(page, "trajectory", "x")
    n = redraws(page)
    drag(page, "start", 80, -140)  # right and up on the screen
    wait_redraw(page, n)
    x, y = data(page, "trajectory", "x"), data(page, "trajectory", "y")
    assert x[0] > -3.1 + 0.5  # the run starts where it was dropped
    assert y[0] > 0.27 + 1.0
    assert x != before_x
    after = page_metrics(page)
    assert after["peak_abs_omega"] != before_metrics["peak_abs_omega"]
    assert after["peak_pos_error"] != before_metrics["peak_pos_error"]
    assert float(page.locator(".rn-robot-x0 input").input_value()) == x[0]
    # the table shows the new value (text inside the widget's shadow DOM)
    page.locator(".rn-metrics").get_by_text(f"{after['peak_abs_omega']:.4g}", exact=True).wait_for(
        timeout=5_000
    )
    assert not page.errors


def test_the_handle_turns_the_start(page: Any) -> None:
    x0 = data(page, "start", "x")[0]
    theta0 = float(page.locator(".rn-robot-theta0 input").input_value())
    n = redraws(page)
    drag(page, "handle", -60, 60)
    wait_redraw(page, n)
    theta = float(page.locator(".rn-robot-theta0 input").input_value())
    assert abs(theta - theta0) > 0.3
    assert data(page, "start", "x")[0] == x0  # turned, not moved
    traj_theta = data(page, "trajectory", "theta")[0]
    assert math.isclose(math.remainder(traj_theta - theta, 2 * math.pi), 0.0, abs_tol=1e-12)


def test_a_bad_value_shows_the_cli_error_and_keeps_the_last_run(
    page: Any, capsys: pytest.CaptureFixture[str], tmp_path: Path
) -> None:
    before = page_metrics(page)
    box = page.locator(".rn-controller-k1 input")
    box.fill("-0.5")
    box.press("Enter")
    error = page.locator(".rn-controller-k1-error")
    error.get_by_text("must be > 0").wait_for(timeout=10_000)
    assert main(["run", "fig2", "--set", "controller.k1=-0.5", "--out", str(tmp_path)]) == 2
    cli_line = capsys.readouterr().err.strip()
    assert error.get_by_text(cli_line, exact=True).count() == 1
    assert page_metrics(page) == before  # the last valid run is still shown
    assert page.locator(".rn-status").get_by_text("showing the last valid run").count() == 1
    n = redraws(page)
    box.fill("0.8")
    box.press("Enter")
    wait_redraw(page, n)
    assert error.get_by_text("ringnav: error").count() == 0


def test_a_baseline_overlays_from_the_same_start(page: Any) -> None:
    page.locator(".rn-baselines").get_by_text("fair circle (SMC)").click()
    page.wait_for_function(
        "Bokeh.documents[0].get_model_by_name('baseline:smc-circle-fair').data.x.length > 0",
        timeout=60_000,
    )
    start = (data(page, "start", "x")[0], data(page, "start", "y")[0])
    base = (data(page, "baseline:smc-circle-fair", "x")[0],
            data(page, "baseline:smc-circle-fair", "y")[0])  # fmt: skip
    assert base == start


def test_play_moves_the_time_cursor(page: Any) -> None:
    page.locator(".rn-play button").click()
    page.wait_for_function("Bokeh.documents[0].get_model_by_name('time').value > 2", timeout=20_000)
    page.locator(".rn-play button").click()  # pause
    t = page.evaluate("Bokeh.documents[0].get_model_by_name('time').value")
    assert 0 < t < 20


def test_export_round_trips_through_ringnav_run(page: Any, tmp_path: Path, artifacts: Path) -> None:
    shown = page_metrics(page)
    with page.expect_download() as info:
        page.locator(".rn-export button").click()
    path = tmp_path / info.value.suggested_filename
    info.value.save_as(path)
    assert path.suffix == ".toml"
    sc = load_scenario(str(path))
    assert sc["robot.x0"] == data(page, "start", "x")[0]
    out = tmp_path / "run"
    assert main(["run", str(path), "--out", str(out), "--no-figures", "--quiet"]) == 0
    cli = json.loads((out / "metrics.json").read_text())
    for key, value in shown.items():
        assert close(value, cli[key]), key
    shot = artifacts / "explorer.png"
    page.screenshot(path=str(shot), full_page=True)
    assert shot.stat().st_size > 50_000
    print(f"screenshot: {shot}")


def test_ctrl_c_stops_the_server_cleanly(served: Any) -> None:
    code, out = served.stop()
    assert code == 0, out
    assert "ringnav explore: stopped" in out
    assert "Traceback" not in out
